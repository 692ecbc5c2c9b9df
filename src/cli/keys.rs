//! MAVLink 2 signing at the command-line edge: where the key comes from (exactly one of
//! `--signing-key FILE`, `--signing-passphrase TEXT` or `MAVPLAN_SIGNING_PASSPHRASE`) and
//! the store of signing timestamps that keeps them rising across runs and processes.
//!
//! The store is `signing.json` in `$MAVPLAN_STATE_DIR`, else `$XDG_STATE_HOME/mavplan`,
//! else `~/.local/state/mavplan`: for each key (named by SHA-256 of the key, never the key)
//! the highest timestamp a run on this host may have used. A run reserves a span of
//! timestamps under an exclusive lock on `signing.lock` (and gives back what it did not
//! use when it ends), and the file is replaced atomically, so two runs never sign with the
//! same timestamp. Must not: sign or verify frames (that is [`mavplan::wire::signing`]),
//! or talk to a vehicle.

use std::collections::BTreeMap;
use std::fs::File;
use std::ops::Range;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use mavplan::wire::connection::{LeaseError, Leases, Signing};
use mavplan::wire::signing::{KeyError, SecretKey, UNITS_PER_S};

use super::io::write_atomic;

/// The environment variable a passphrase may come from (so it stays out of shell history).
pub const PASSPHRASE_ENV: &str = "MAVPLAN_SIGNING_PASSPHRASE";

/// How many timestamps a run reserves at a time: one second's worth, so a run signs at the
/// clock's pace and a run beside it starts at most a second ahead.
const LEASE_SPAN: u64 = UNITS_PER_S;

/// Where the signing key comes from, and the link id we sign with.
#[derive(Debug, Clone, Default, Args)]
pub struct SigningArgs {
    /// Sign with the key in FILE: 32 raw bytes, or 64 hex characters.
    #[arg(long, value_name = "FILE")]
    pub signing_key: Option<PathBuf>,
    /// Sign with the key SHA-256(TEXT), as MAVProxy's `signing setup TEXT` makes it
    /// (or set MAVPLAN_SIGNING_PASSPHRASE).
    #[arg(long, value_name = "TEXT")]
    pub signing_passphrase: Option<String>,
    /// The signing link id our frames carry.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub signing_link_id: u8,
}

/// A signing argument that cannot be used: bad input (exit 2).
#[derive(Debug, thiserror::Error)]
pub enum SigningArgError {
    /// More than one key source.
    #[error("give one signing key source, not {0}")]
    TwoSources(String),
    /// The key file cannot be read.
    #[error("cannot read the signing key {}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The key file holds no key.
    #[error("{}", path.display())]
    Key {
        path: PathBuf,
        #[source]
        source: KeyError,
    },
    /// `signing setup` without a key to set.
    #[error("signing setup needs a key: --signing-key, --signing-passphrase or MAVPLAN_SIGNING_PASSPHRASE (or --disable)")]
    NoKey,
    /// A key, and MAVLink 1, which cannot carry a signature.
    #[error("MAVLink 1 frames cannot be signed: drop the signing key or --mavlink1")]
    MavlinkV1,
}

impl SigningArgs {
    /// The key of this run, if any: from the file, the passphrase or `env_passphrase`
    /// (the value of [`PASSPHRASE_ENV`]).
    ///
    /// Fails when more than one source is given or the key file holds no key.
    pub fn key(
        &self,
        env_passphrase: Option<String>,
    ) -> Result<Option<SecretKey>, SigningArgError> {
        let env_passphrase = env_passphrase.filter(|p| !p.is_empty());
        let given: Vec<&str> = [
            self.signing_key.as_ref().map(|_| "--signing-key"),
            self.signing_passphrase
                .as_ref()
                .map(|_| "--signing-passphrase"),
            env_passphrase.as_ref().map(|_| PASSPHRASE_ENV),
        ]
        .into_iter()
        .flatten()
        .collect();
        if given.len() > 1 {
            return Err(SigningArgError::TwoSources(given.join(" and ")));
        }
        if let Some(path) = &self.signing_key {
            let bytes = std::fs::read(path).map_err(|source| SigningArgError::Read {
                path: path.clone(),
                source,
            })?;
            return SecretKey::from_file_bytes(&bytes)
                .map(Some)
                .map_err(|source| SigningArgError::Key {
                    path: path.clone(),
                    source,
                });
        }
        Ok(self
            .signing_passphrase
            .as_deref()
            .or(env_passphrase.as_deref())
            .map(SecretKey::from_passphrase))
    }

    /// [`SigningArgs::key`] with the passphrase from the environment.
    ///
    /// Fails as [`SigningArgs::key`] does.
    pub fn key_from_env(&self) -> Result<Option<SecretKey>, SigningArgError> {
        self.key(std::env::var(PASSPHRASE_ENV).ok())
    }

    /// The signing of this run's link, if a key is given: timestamps from the store where
    /// the environment says.
    ///
    /// Fails when the key cannot be had, or there is no folder for the store.
    pub fn link_signing(&self) -> anyhow::Result<Option<Signing>> {
        let Some(key) = self.key_from_env()? else {
            return Ok(None);
        };
        let store = TimestampStore::from_env()?;
        Ok(Some(Signing::new(
            key,
            self.signing_link_id,
            Box::new(store),
            0,
        )))
    }
}

/// The folder of the timestamp store, from `MAVPLAN_STATE_DIR`, `XDG_STATE_HOME` and `HOME`
/// as `var` reads them.
pub fn state_dir(var: impl Fn(&str) -> Option<String>) -> Option<PathBuf> {
    let set = |name: &str| var(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    set("MAVPLAN_STATE_DIR")
        .or_else(|| set("XDG_STATE_HOME").map(|d| d.join("mavplan")))
        .or_else(|| set("HOME").map(|d| d.join(".local/state/mavplan")))
}

/// The store of signing timestamps in one folder.
#[derive(Debug, Clone)]
pub struct TimestampStore {
    dir: PathBuf,
}

/// The file's form: key fingerprint → the highest timestamp reserved with that key.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
struct Stored {
    keys: BTreeMap<String, u64>,
}

impl TimestampStore {
    /// The store in `dir` (created when first written).
    pub fn new(dir: PathBuf) -> Self {
        Self { dir }
    }

    /// The store where the environment says ([`state_dir`]).
    ///
    /// Fails when neither a state folder nor `HOME` is set.
    pub fn from_env() -> anyhow::Result<Self> {
        state_dir(|name| std::env::var(name).ok())
            .map(Self::new)
            .context("no folder for the signing timestamps: set MAVPLAN_STATE_DIR or HOME")
    }

    fn path(&self) -> PathBuf {
        self.dir.join("signing.json")
    }

    /// Reserves `span` timestamps for `key`, none below `now` (the clock's timestamp) and
    /// all above any reserved before, by this or another process.
    ///
    /// Fails when the folder cannot be created, locked, read or written, or the file is
    /// not a store.
    pub fn reserve(&self, key: &SecretKey, now: u64, span: u64) -> anyhow::Result<Range<u64>> {
        self.update(key, |last| {
            let start = last.map_or(now, |last| now.max(last + 1));
            (Some(start + span - 1), start..start + span)
        })
    }

    /// Gives back the `unused` end of the last reservation for `key`, if no reservation
    /// came after it (the next then starts at `unused.start` or the clock).
    ///
    /// Fails as [`TimestampStore::reserve`] does.
    pub fn release(&self, key: &SecretKey, unused: Range<u64>) -> anyhow::Result<()> {
        self.update(key, |last| {
            let ours = !unused.is_empty() && last == Some(unused.end - 1);
            (ours.then(|| unused.start.saturating_sub(1)), ())
        })
    }

    /// Reads the entry of `key`, lets `change` say its new value (`None`: unchanged), and
    /// writes it back, all under the lock.
    fn update<T>(
        &self,
        key: &SecretKey,
        change: impl FnOnce(Option<u64>) -> (Option<u64>, T),
    ) -> anyhow::Result<T> {
        std::fs::create_dir_all(&self.dir)
            .with_context(|| format!("cannot create {}", self.dir.display()))?;
        let lock_path = self.dir.join("signing.lock");
        let lock = File::create(&lock_path)
            .with_context(|| format!("cannot open {}", lock_path.display()))?;
        lock.lock()
            .with_context(|| format!("cannot lock {}", lock_path.display()))?;
        let path = self.path();
        let mut stored = read_store(&path)?;
        let fingerprint = key.fingerprint();
        let (new, out) = change(stored.keys.get(&fingerprint).copied());
        if let Some(new) = new {
            stored.keys.insert(fingerprint, new);
            let text = serde_json::to_string_pretty(&stored).context("cannot write the store")?;
            write_atomic(&path, format!("{text}\n").as_bytes())?;
        }
        // Dropping the file releases the lock.
        drop(lock);
        Ok(out)
    }
}

impl Leases for TimestampStore {
    fn lease(&mut self, key: &SecretKey, now: u64) -> Result<Range<u64>, LeaseError> {
        self.reserve(key, now, LEASE_SPAN)
            .map_err(|err| LeaseError(err.into()))
    }

    fn release(&mut self, key: &SecretKey, unused: Range<u64>) {
        if let Err(err) = TimestampStore::release(self, key, unused) {
            // The reservation stands: the next run starts above it, which is safe.
            tracing::warn!("{err:#}");
        }
    }
}

fn read_store(path: &Path) -> anyhow::Result<Stored> {
    match std::fs::read_to_string(path) {
        Ok(text) => serde_json::from_str(&text)
            .with_context(|| format!("{} is not a signing timestamp store", path.display())),
        Err(err) if err.kind() == std::io::ErrorKind::NotFound => Ok(Stored::default()),
        Err(err) => Err(err).with_context(|| format!("cannot read {}", path.display())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(file: Option<PathBuf>, passphrase: Option<&str>) -> SigningArgs {
        SigningArgs {
            signing_key: file,
            signing_passphrase: passphrase.map(str::to_string),
            signing_link_id: 0,
        }
    }

    #[test]
    fn exactly_one_key_source() {
        let dir = tempfile::tempdir().unwrap();
        let hex = dir.path().join("key.hex");
        std::fs::write(&hex, format!("{}\n", "ab".repeat(32))).unwrap();
        let short = dir.path().join("short.bin");
        std::fs::write(&short, [1u8; 31]).unwrap();
        let abc = Some(SecretKey::from_passphrase("abc"));

        assert_eq!(args(None, None).key(None).unwrap(), None);
        assert_eq!(args(None, Some("abc")).key(None).unwrap(), abc);
        assert_eq!(args(None, None).key(Some("abc".into())).unwrap(), abc);
        assert_eq!(
            args(Some(hex.clone()), None).key(None).unwrap(),
            Some(SecretKey::new([0xab; 32]))
        );
        let two = args(Some(hex.clone()), None).key(Some("abc".into()));
        let text = two.unwrap_err().to_string();
        assert!(
            text.contains("--signing-key and MAVPLAN_SIGNING_PASSPHRASE"),
            "{text}"
        );
        assert!(matches!(
            args(None, Some("x")).key(Some("y".into())),
            Err(SigningArgError::TwoSources(_))
        ));
        assert!(matches!(
            args(Some(short), None).key(None),
            Err(SigningArgError::Key {
                source: KeyError::Size(31),
                ..
            })
        ));
        assert!(matches!(
            args(Some(dir.path().join("none")), None).key(None),
            Err(SigningArgError::Read { .. })
        ));
    }

    #[test]
    fn the_state_folder_follows_the_environment() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(
            state_dir(env(&[("HOME", "/h")])),
            Some("/h/.local/state/mavplan".into())
        );
        assert_eq!(
            state_dir(env(&[("HOME", "/h"), ("XDG_STATE_HOME", "/x")])),
            Some("/x/mavplan".into())
        );
        assert_eq!(
            state_dir(env(&[
                ("XDG_STATE_HOME", "/x"),
                ("MAVPLAN_STATE_DIR", "/m")
            ])),
            Some("/m".into())
        );
        assert_eq!(state_dir(env(&[])), None);
    }

    #[test]
    fn reservations_rise_across_runs_and_name_the_key_by_its_hash() {
        let dir = tempfile::tempdir().unwrap();
        let store = TimestampStore::new(dir.path().join("state"));
        let key = SecretKey::from_passphrase("abc");
        let other = SecretKey::from_passphrase("other");
        assert_eq!(store.reserve(&key, 1000, 10).unwrap(), 1000..1010);
        // A clock that went back does not bring timestamps back.
        assert_eq!(store.reserve(&key, 5, 10).unwrap(), 1010..1020);
        assert_eq!(store.reserve(&key, 5000, 10).unwrap(), 5000..5010);
        assert_eq!(store.reserve(&other, 5, 10).unwrap(), 5..15);
        // What a run did not use goes back, unless someone reserved after it.
        store.release(&key, 5003..5010).unwrap();
        assert_eq!(store.reserve(&key, 0, 10).unwrap(), 5003..5013);
        store.release(&key, 5003..5010).unwrap();
        assert_eq!(store.reserve(&key, 0, 10).unwrap(), 5013..5023);
        store.release(&key, 5023..5023).unwrap();
        assert_eq!(store.reserve(&key, 0, 1).unwrap(), 5023..5024);
        let text = std::fs::read_to_string(dir.path().join("state/signing.json")).unwrap();
        assert!(text.contains(&key.fingerprint()), "{text}");
        assert!(!text.contains(&key.bytes().map(|b| format!("{b:02x}")).concat()));
    }

    /// Set in the child processes of the next test: where they reserve.
    const CHILD_ENV: &str = "MAVPLAN_TEST_STORE_CHILD";

    #[test]
    fn concurrent_processes_never_share_a_timestamp() {
        if let Ok(dir) = std::env::var(CHILD_ENV) {
            // A child: reserve 50 spans and print them.
            let store = TimestampStore::new(PathBuf::from(dir));
            let key = SecretKey::from_passphrase("shared");
            for _ in 0..50 {
                let range = store.reserve(&key, 0, 3).unwrap();
                println!("reserved {} {}", range.start, range.end);
            }
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let exe = std::env::current_exe().unwrap();
        // The harness names a test by its path below the crate.
        let (_, module) = module_path!()
            .split_once("::")
            .expect("a module below the crate");
        let this_test = format!("{module}::concurrent_processes_never_share_a_timestamp");
        let children: Vec<_> = (0..4)
            .map(|_| {
                std::process::Command::new(&exe)
                    .args(["--exact", &this_test, "--nocapture", "--test-threads=1"])
                    .env(CHILD_ENV, dir.path())
                    .stdout(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        let mut ranges = Vec::new();
        for child in children {
            let out = child.wait_with_output().unwrap();
            assert!(out.status.success());
            for line in String::from_utf8(out.stdout).unwrap().lines() {
                // The harness may print its "test … " on the line of the first.
                if let Some((_, rest)) = line.split_once("reserved ") {
                    let (a, b) = rest.split_once(' ').unwrap();
                    ranges.push(a.parse::<u64>().unwrap()..b.parse::<u64>().unwrap());
                }
            }
        }
        assert_eq!(ranges.len(), 200);
        ranges.sort_by_key(|r| r.start);
        for pair in ranges.windows(2) {
            assert!(pair[0].end <= pair[1].start, "{pair:?} overlap");
        }
        assert_eq!(ranges.last().unwrap().end, 600);
    }
}
