//! Property tests ("fuzzing") of the waveform reader and the beat and feature analysis: arbitrary bytes, CSVs of
//! arbitrary numbers (NaN, inf, 1e300, ragged rows, words, a BOM), and realistic pulses under random unit
//! scalings of time and pressure, noise, jitter and lengths. Every input must give an error or a result, never a
//! panic; every result must be finite, with its onsets inside the record's time span.
//!
//! The reader is the CLI's own module, compiled in here (`#[path]`): it parses bytes without touching files.
//! The number of cases per property is `SPHYGMO_FUZZ_CASES` (default 256: about 3 s in all under `cargo test`'s
//! profile here; 2000 take about 22 s); the seed is fixed, so a run is reproducible. Inputs that once failed are kept in
//! [`regression_corpus`].

#[allow(dead_code)]
#[path = "../src/waveform_csv.rs"]
mod waveform_csv;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use sphygmo::analysis::beats::{detect_beats, BeatOptions};
use sphygmo::analysis::features::{extract_features, FeatureOptions};
use sphygmo::analysis::impedance::input_impedance;
use sphygmo::analysis::pwv::foot_to_foot_delay;
use sphygmo::analysis::record::assess_beats;
use sphygmo::analysis::separation::{separate, SeparationOptions};
use std::path::Path;
use waveform_csv::Waveforms;

fn cases() -> u32 {
    std::env::var("SPHYGMO_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
}

/// A runner with a fixed seed and no failure files written into the source tree.
fn runner(seed: u8) -> TestRunner {
    let config = Config { cases: cases(), failure_persistence: None, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// Onsets (s from the first sample) must be finite, increasing and within the signal of `len` samples.
fn check_onsets(onsets: &[f64], len: usize, dt: f64) -> Result<(), TestCaseError> {
    let span = (len - 1) as f64 * dt;
    for (i, &t) in onsets.iter().enumerate() {
        prop_assert!(t.is_finite() && (0.0..=span).contains(&t), "onset {t} outside 0..={span}");
        prop_assert!(i == 0 || t > onsets[i - 1], "onsets not increasing: {onsets:?}");
    }
    Ok(())
}

/// The analyses on a signal: no panic; every Ok result finite and inside the record.
fn analyse_signal(x: &[f64], dt: f64) -> Result<(), TestCaseError> {
    if let Ok(beats) = detect_beats(x, dt, &BeatOptions::default()) {
        check_onsets(&beats.onsets_s, x.len(), dt)?;
        prop_assert!(beats.periods_s.iter().all(|p| p.is_finite() && *p > 0.0));
        prop_assert!(beats.heart_rate_bpm().is_finite());
        for w in assess_beats(x, dt, &beats) {
            prop_assert!(!w.to_string().is_empty());
        }
    }
    if let Ok(set) = extract_features(x, dt, &FeatureOptions::default()) {
        prop_assert!(!set.beats.is_empty());
        prop_assert!(set.mean.is_finite(), "{:?}", set.mean);
        let onsets: Vec<f64> = set.beats.iter().map(|b| b.onset_s).collect();
        check_onsets(&onsets, x.len(), dt)?;
        for b in &set.beats {
            prop_assert!(b.features.is_finite(), "{:?}", b.features);
            prop_assert!(b.onset_s + b.features.period_s <= (x.len() - 1) as f64 * dt + 1e-9);
            prop_assert!(b.features.time_to_peak_s >= 0.0 && b.features.time_to_peak_s <= b.features.period_s);
        }
    }
    // The same signal as a flow (a shifted copy of itself): the paired analyses must not panic either.
    let flow: Vec<f64> = x.iter().map(|v| v - x.iter().copied().fold(f64::INFINITY, f64::min) + 1.0).collect();
    if let Ok(s) = separate(x, &flow, dt, &SeparationOptions::default()) {
        prop_assert!(s.z0.is_finite() && s.reflection_magnitude.is_finite());
        check_onsets(&s.beats.onsets_s, x.len(), dt)?;
    }
    if x.len() >= 4 {
        if let Ok(z) = input_impedance(x, &flow, dt, 1, 10) {
            prop_assert!(z.harmonics.iter().all(|h| h.pressure_amplitude.is_finite() && h.flow_amplitude.is_finite()));
        }
    }
    if let Ok(t) = foot_to_foot_delay(x, x, dt, &BeatOptions::default()) {
        prop_assert!(t.mean_s.is_finite() && t.mean_s > 0.0);
    }
    Ok(())
}

/// The CLI's path through a file: parse, time column, pressure column, unit check, analyses.
fn analyse_csv(bytes: &[u8]) -> Result<(), TestCaseError> {
    let Ok(w) = Waveforms::parse(Path::new("fuzz.csv"), bytes) else { return Ok(()) };
    let Ok(sampling) = w.sampling("time_s", 16) else { return Ok(()) };
    prop_assert!(
        sampling.dt.is_finite() && sampling.dt > 0.0 && sampling.dt <= sphygmo::analysis::record::MAX_STEP_S,
        "{sampling:?}"
    );
    prop_assert!(sampling.rows >= 16 && sampling.end().is_finite());
    let Some(col) = w.first_with_suffix("_pressure_mmhg").map(str::to_string) else { return Ok(()) };
    let Ok(x) = w.column(&col) else { return Ok(()) };
    prop_assert!(x.iter().all(|v| v.is_finite()));
    prop_assert!(x.len() == sampling.rows || x.len() == 3 * sampling.rows);
    let plausible = w.check_mmhg(&col, &x).is_ok();
    // The analyses themselves must hold on any finite signal, plausible or not.
    analyse_signal(&x, sampling.dt)?;
    if plausible {
        if let Ok(set) = extract_features(&x, sampling.dt, &FeatureOptions::default()) {
            for b in &set.beats {
                let t = w.file_time(&sampling, b.onset_s);
                prop_assert!(
                    (sampling.t0..=sampling.end()).contains(&t),
                    "onset {t} outside the file's {}..={}",
                    sampling.t0,
                    sampling.end()
                );
            }
        }
    }
    Ok(())
}

/// A cell: a number of any size or kind, or junk.
fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        2 => any::<f64>().prop_map(|v| format!("{v}")),
        1 => prop_oneof![
            Just("NaN".to_string()),
            Just("inf".to_string()),
            Just("-inf".to_string()),
            Just("1e300".to_string()),
            Just("-1e300".to_string()),
            Just("".to_string()),
            Just("abc".to_string()),
            Just("\"1,5\"".to_string()),
            Just("0x10".to_string()),
        ],
        1 => (0i64..100).prop_map(|v| v.to_string()),
    ]
}

/// A CSV of random numbers: a header with a time and a pressure column or not, rows of random lengths.
fn random_csv() -> impl Strategy<Value = Vec<u8>> {
    (
        any::<bool>(),
        any::<bool>(),
        1usize..5,
        proptest::collection::vec((proptest::collection::vec(cell(), 0..6), any::<bool>()), 0..120),
    )
        .prop_map(|(bom, comment, ncols, rows)| {
            let mut s = String::new();
            if bom {
                s.push('\u{feff}');
            }
            if comment {
                s.push_str("# periodic_beat_s = 0.8\n");
            }
            let names = ["time_s", "x_pressure_mmhg", "x_flow_ml_s", "other", "time_s"];
            s.push_str(&names[..ncols].join(","));
            s.push('\n');
            for (cells, ragged) in rows {
                let cells: Vec<String> = if ragged { cells } else { cells.into_iter().cycle().take(ncols).collect() };
                s.push_str(&cells.join(","));
                s.push('\n');
            }
            s.into_bytes()
        })
}

/// A realistic pulse record under random time and pressure units, noise, sampling, length and defects.
#[derive(Debug, Clone)]
struct PulseCase {
    hr_bpm: f64,
    diastolic: f64,
    pulse_pressure: f64,
    dt: f64,
    seconds: f64,
    t0: f64,
    time_scale: f64,
    pressure_scale: f64,
    noise: f64,
    jitter: bool,
    duplicate: bool,
    periodic: bool,
    seed: u64,
}

fn pulse_case() -> impl Strategy<Value = PulseCase> {
    (
        (20.0f64..250.0, -20.0f64..150.0, 0.0f64..120.0),
        prop_oneof![Just(1e-3), Just(2e-3), Just(4e-3), Just(1e-2), Just(2e-2), 1e-4f64..3e-2],
        (0.05f64..10.0, -100.0f64..100.0),
        prop_oneof![Just(1.0), Just(1.0), Just(1e3), Just(1e-3), Just(1.0 / 60.0), Just(1e6)],
        prop_oneof![Just(1.0), Just(1.0), Just(1.0 / 7.50062), Just(133.322), Just(-1.0), Just(1e-300), Just(1e300)],
        (prop_oneof![Just(0.0), 0.0f64..5.0, 5.0f64..100.0], any::<bool>(), any::<bool>(), any::<bool>()),
        any::<u64>(),
    )
        .prop_map(
            |(
                (hr_bpm, diastolic, pulse_pressure),
                dt,
                (seconds, t0),
                time_scale,
                pressure_scale,
                (noise, jitter, duplicate, periodic),
                seed,
            )| PulseCase {
                hr_bpm,
                diastolic,
                pulse_pressure,
                dt,
                seconds,
                t0,
                time_scale,
                pressure_scale,
                noise,
                jitter,
                duplicate,
                periodic,
                seed,
            },
        )
}

impl PulseCase {
    fn csv(&self) -> Vec<u8> {
        let mut state = self.seed;
        let mut uniform = move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let period = 60.0 / self.hr_bpm;
        let n = ((self.seconds / self.dt) as usize).min(20_000);
        let mut s = String::new();
        if self.periodic {
            s.push_str(&format!("# periodic_beat_s = {period}\n"));
        }
        s.push_str("time_s,site_pressure_mmhg,site_flow_ml_s\n");
        for i in 0..n {
            let t = i as f64 * self.dt;
            let tau = (t + 0.37 * period) % period;
            let sys = 0.35 * period;
            let p = if tau < sys {
                self.diastolic + self.pulse_pressure * (std::f64::consts::PI * tau / sys).sin().powf(1.5)
            } else {
                self.diastolic + 0.25 * self.pulse_pressure * (-(tau - sys) / (0.4 * period)).exp()
            };
            let p = (p + self.noise * (uniform() - 0.5)) * self.pressure_scale;
            let mut time = (self.t0 + t) * self.time_scale;
            if self.jitter {
                time += 0.2 * self.dt * self.time_scale * (uniform() - 0.5);
            }
            let row = format!("{time:.9e},{p:.6e},{:.4}\n", 50.0 + 10.0 * (tau / period));
            s.push_str(&row);
            if self.duplicate && i == n / 2 {
                s.push_str(&row);
            }
        }
        s.into_bytes()
    }
}

#[test]
fn arbitrary_bytes_never_panic() {
    runner(1).run(&proptest::collection::vec(any::<u8>(), 0..3000), |bytes| analyse_csv(&bytes)).unwrap();
}

#[test]
fn arbitrary_number_tables_never_panic() {
    runner(2).run(&random_csv(), |bytes| analyse_csv(&bytes)).unwrap();
}

#[test]
fn realistic_pulses_in_any_unit_never_panic_and_give_finite_results() {
    runner(3).run(&pulse_case(), |case| analyse_csv(&case.csv())).unwrap();
}

#[test]
fn the_library_holds_on_any_finite_signal_and_any_step() {
    let strategy = (
        proptest::collection::vec(
            prop_oneof![4 => -1e3f64..1e3, 1 => any::<f64>().prop_filter("finite", |v| v.is_finite())],
            0..3000,
        ),
        prop_oneof![Just(1e-3), Just(1.0), Just(0.075), Just(0.074), Just(1e-300), Just(1e300), 1e-5f64..0.1],
    );
    runner(4).run(&strategy, |(x, dt)| analyse_signal(&x, dt)).unwrap();
}

/// Inputs that once failed (the first: a time column in ms, which used to panic in beat detection), and the
/// edge cases named in issue #11. Each must give an error or a finite result, never a panic.
#[test]
fn regression_corpus() {
    let pulse = |time_scale: f64, pressure_scale: f64| {
        PulseCase {
            hr_bpm: 75.0,
            diastolic: 80.0,
            pulse_pressure: 40.0,
            dt: 1e-3,
            seconds: 6.0,
            t0: 0.0,
            time_scale,
            pressure_scale,
            noise: 0.0,
            jitter: false,
            duplicate: false,
            periodic: false,
            seed: 1,
        }
        .csv()
    };
    let mut corpus: Vec<(&str, Vec<u8>)> = vec![
        ("empty", b"".to_vec()),
        ("header only", b"time_s,a_pressure_mmhg\n".to_vec()),
        ("one row", b"time_s,a_pressure_mmhg\n0,80\n".to_vec()),
        ("BOM", b"\xEF\xBB\xBFtime_s,a_pressure_mmhg\n0,80\n0.001,81\n".to_vec()),
        ("ragged", b"time_s,a_pressure_mmhg\n0,80\n0.001\n0.002,1,2,3\n".to_vec()),
        ("binary", vec![0u8, 159, 146, 150, 10, 255, 254, 0, 44, 10]),
        ("huge times", b"time_s,a_pressure_mmhg\n-1.7e308,80\n1.7e308,81\n".to_vec()),
        ("ms time column", pulse(1e3, 1.0)),
        ("time in minutes", pulse(1.0 / 60.0, 1.0)),
        ("kPa", pulse(1.0, 1.0 / 7.50062)),
        ("negative", pulse(1.0, -1.0)),
        ("near f64::MAX", pulse(1.0, 1e306)),
        ("subnormal", pulse(1.0, 1e-310)),
    ];
    let mut constant = String::from("time_s,a_pressure_mmhg\n");
    for i in 0..3000 {
        constant.push_str(&format!("{},93\n", i as f64 * 1e-3));
    }
    corpus.push(("constant", constant.into_bytes()));
    // Found by a longer fuzz run (5000 cases): noise nearly five times the pulse pressure put a beat's maximum on
    // its first sample, and the parabolic vertex half a sample before the onset (time to peak < 0).
    let noisy = PulseCase {
        hr_bpm: 98.33782005961795,
        diastolic: 0.0,
        pulse_pressure: 15.101346645220888,
        dt: 0.004,
        seconds: 1.6090611372334678,
        t0: 0.0,
        time_scale: 1.0,
        pressure_scale: 1.0,
        noise: 70.69820614168546,
        jitter: false,
        duplicate: false,
        periodic: false,
        seed: 312704354906525513,
    };
    corpus.push(("noise five times the pulse", noisy.csv()));
    let mut garbage = String::from("time_s,a_pressure_mmhg\n");
    for i in 0..20_000 {
        garbage.push_str(&format!("{i},{}\n", ["x", "1e400", "-0", "nan", "∞"][i % 5]));
    }
    corpus.push(("garbage", garbage.into_bytes()));
    for (name, bytes) in &corpus {
        let outcome = std::panic::catch_unwind(|| analyse_csv(bytes));
        match outcome {
            Ok(Ok(())) => {}
            Ok(Err(e)) => panic!("{name}: {e}"),
            Err(_) => panic!("{name}: panicked"),
        }
    }
    // Found by the fuzz tests: a pulse with one sample near f64::MAX overflowed only the sharper (20 Hz) copy
    // of beat detection, whose NaN slope vertex then panicked in `clamp`.
    let mut spiky: Vec<f64> = (0..3000).map(|i| 80.0 + 40.0 * ((i % 800) as f64 / 800.0)).collect();
    spiky[1500] = 1.7e308;
    spiky[1501] = -1.7e308;
    for dt in [1e-3, 1e-4, 0.074, 0.075] {
        assert!(std::panic::catch_unwind(|| analyse_signal(&spiky, dt)).is_ok(), "spiky record, dt {dt}");
    }
    // The named classes give the named errors.
    let err = |bytes: &[u8]| {
        let w = Waveforms::parse(Path::new("r.csv"), bytes).unwrap();
        w.sampling("time_s", 16).err().map(|e| format!("{e:#}")).unwrap_or_default()
    };
    assert!(err(&pulse(1e3, 1.0)).contains("milliseconds"));
    assert!(err(&pulse(1.0 / 60.0, 1.0)).contains("not minutes or hours"));
    let w = Waveforms::parse(Path::new("r.csv"), &pulse(1.0, 1.0 / 7.50062)).unwrap();
    let x = w.column("site_pressure_mmhg").unwrap();
    assert!(format!("{:#}", w.check_mmhg("site_pressure_mmhg", &x).unwrap_err()).contains("looks like kPa"));
    let bom = Waveforms::parse(Path::new("r.csv"), b"\xEF\xBB\xBFtime_s,a\n0,1\n").unwrap();
    assert!(bom.has("time_s"), "the BOM is not part of the first column's name");
}
