//! Converter speed: a 10,000-point trajectory (1000 s in 0.1 s slots, a 2.4 km weaving
//! pass at 1.5–3.5 m/s) becomes a shaped mission. Run with `cargo bench --bench convert`.
//! Prints the median of several runs of the waypoint pick alone and of the whole
//! conversion (pick, speed shaping by replay, items, final replay).

use std::time::{Duration, Instant};

use mavplan::convert::{self, resample, Input, Options};
use mavplan::geo::Geodetic;
use mavplan::system::Timed;

/// The pass's duration, seconds.
const T_END_S: f64 = 1000.0;

/// `points` points over [`T_END_S`], with their slot length.
fn trajectory(points: usize) -> (Vec<[f64; 2]>, f64) {
    let t_end = T_END_S;
    let slot_s = t_end / (points - 1) as f64;
    let pi = std::f64::consts::PI;
    let points = (0..points)
        .map(|i| {
            let t = slot_s * i as f64;
            let u = t / t_end - 0.02 * (6.0 * pi * t / t_end).sin();
            [
                2000.0 * u,
                120.0 * (3.0 * pi * u).sin() + 30.0 * (11.0 * pi * u).sin(),
            ]
        })
        .collect();
    (points, slot_s)
}

fn median(mut runs: Vec<Duration>) -> Duration {
    runs.sort();
    runs[runs.len() / 2]
}

fn main() {
    let (points, slot_s) = trajectory(10_000);
    let plan = Timed {
        points_m: &points,
        slot_s,
    };
    let options = Options::default();
    let input = Input {
        fence: None,
        trajectory: plan,
        altitude_m: 30.0,
        origin: Geodetic {
            lat_deg: 51.80934,
            lon_deg: -0.37259,
            alt_m: 128.0,
        },
    };
    let pick: Vec<Duration> = (0..9)
        .map(|_| {
            let start = Instant::now();
            let marks = resample::waypoints(plan, &options.tolerances, &options.vehicle, 1.0);
            std::hint::black_box(marks);
            start.elapsed()
        })
        .collect();
    let mut last = None;
    let whole: Vec<Duration> = (0..5)
        .map(|_| {
            let start = Instant::now();
            let c = convert::convert(&input, &options).expect("converts");
            let elapsed = start.elapsed();
            last = Some(c);
            elapsed
        })
        .collect();
    let c = last.expect("ran");
    println!(
        "convert 10,000 points: waypoint pick {:.2} ms, whole conversion {:.1} ms (median); {} items, max position error {:.2} m at {:.1} s, arrival {:+.2} s",
        median(pick).as_secs_f64() * 1e3,
        median(whole).as_secs_f64() * 1e3,
        c.mission.len(),
        c.report.figures.max_deviation_m,
        c.report.figures.max_deviation_at_s,
        c.report.figures.arrival_error_s.unwrap()
    );
}
