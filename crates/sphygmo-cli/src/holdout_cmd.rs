//! `sphygmo selftest` in its hold-out modes (issue #16): `--truth full`, `--noise-percent`/`--drift-mmhg`,
//! `--perturb-others`. Each case is made by `sphygmo::estimate::holdout` (its truth read from the run), tiled into
//! a record with its noise and drift and estimated through the path of `sphygmo estimate`; the errors are printed
//! per case and per parameter beside the thesis's table that corresponds, with "guessing the centre of each range"
//! on the same cases and the 90 % intervals' coverage and median width where the estimate has a posterior.

use crate::estimate_cmd::axis_flag;
use crate::selftest_cmd::{clinical_json, opt, SelftestArgs, TruthArg};
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use sphygmo::estimate::holdout::{
    estimate_case, summarize, CaseMaker, HoldoutOptions, HoldoutResult, Truth, FULL_TRUTH_PV_RANGE_MMHG,
    MAX_DRAWS_PER_CASE, RECORD_BEATS,
};
use sphygmo::estimate::inversion::Feature;
use sphygmo::estimate::library::Library;
use sphygmo::estimate::pulse::PulseRequest;
use sphygmo::estimate::selftest::{thesis_cases, thesis_result, ThesisResult, THESIS_RESULTS};
use sphygmo::estimate::{Axis, ScreeningCriteria};
use sphygmo::network::Network;
use sphygmo::solver::Parameters;
use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

/// The thesis's table for this condition (its numbers: `THESIS_RESULTS` in `sphygmo::estimate::selftest`, read
/// from the thesis's Tables 4.12–4.14 and 4.17 as `data/standard-case/thesis-results.csv` records them). Table 4.12
/// is radial with nothing fixed, 4.13 radial with CVP fixed, 4.14 carotid with CVP fixed (all Table 4.7's 19 reduced
/// cases without noise: the thesis has no table with noise or drift, so a noisy run is shown beside the noiseless
/// table of its site and fixed set), 4.17 the 18 cases with the other 21 parameters randomized, HR and CVP fixed.
/// The thesis's table for this condition: Table 4.17 (radial, 27 randomized, HR and CVP fixed) when the other
/// parameters are perturbed at the radial site, else the one with the same site and fixed set.
fn thesis_row(site: &str, fixed: &[bool; 6], perturbed: bool) -> Option<&'static ThesisResult> {
    if perturbed {
        return THESIS_RESULTS.iter().find(|r| r.table == "4.17").filter(|_| site == "radial");
    }
    thesis_result(site, fixed)
}

pub fn run(
    args: &SelftestArgs,
    library: &Library,
    net: &Network,
    base: &Parameters,
    fixed: [bool; 6],
    features: Vec<Feature>,
) -> Result<ExitCode> {
    // The hold-out modes read one site's pulse, as `estimate --waveform` does.
    let site = match args.site.as_slice() {
        [one] => one.clone(),
        _ => {
            bail!("the hold-out modes (--truth full, --noise-percent, --drift-mmhg, --perturb-others) read one --site")
        }
    };
    let truth = match args.truth {
        TruthArg::Reduced => Truth::Reduced,
        TruthArg::Full => Truth::Full,
    };
    let options = HoldoutOptions {
        truth,
        noise_percent: args.noise_percent,
        drift_mmhg: args.drift_mmhg,
        perturb_others: args.perturb_others,
        seed: args.seed,
    };
    let criteria = ScreeningCriteria::new(library.header.map_range_mmhg, library.header.co_range_ml_s)?;
    let maker = CaseMaker {
        network: net,
        base,
        physics: library.header.physics,
        features: library.header.features.options(),
        space: library.header.space(),
        criteria,
        site: site.clone(),
        options,
    };
    let default_cases = if truth == Truth::Reduced { "thesis" } else { "20" };
    let thesis = match args.cases.as_deref().unwrap_or(default_cases).trim() {
        "thesis" if truth == Truth::Full => {
            bail!("--cases thesis is Table 4.7's reduced-model cases: with --truth full give a number of cases")
        }
        "thesis" => Some(thesis_cases()),
        _ => None,
    };
    let count = match &thesis {
        Some(c) => c.len(),
        None => {
            let n = args.cases.as_deref().unwrap_or(default_cases).trim();
            let n: usize = n.parse().with_context(|| format!("--cases `{n}` is neither `thesis` nor a number"))?;
            if n == 0 || n > 10_000 {
                bail!("--cases must be `thesis` or 1..=10000");
            }
            n
        }
    };
    let request = PulseRequest {
        site: site.clone(),
        features: features.clone(),
        fixed: [None; 6],
        scaling: None,
        shepard: args.common.shepard(),
        inversion: args.common.inversion()?,
        posterior: args.common.posterior(crate::library_cmd::load_discrepancy(
            &args.library,
            library,
            &[(&site, &features)],
        )?)?,
        hr_from_period: !args.common.free_hr,
    };
    let bar = ProgressBar::new(count as u64);
    bar.set_style(ProgressStyle::with_template("{spinner} case {pos}/{len} [{elapsed} / eta {eta}]").expect("valid"));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build()?;
    let started = Instant::now();
    let all: Vec<(usize, Result<HoldoutResult, String>)> = pool.install(|| {
        (0..count)
            .into_par_iter()
            .map(|i| {
                let made = match &thesis {
                    Some(c) => maker.reduced_case_at(i, &c[i].label, c[i].truth),
                    None => maker.case(i),
                };
                let r =
                    made.map(|c| estimate_case(library, &request, &fixed, &options, i, c)).map_err(|e| e.to_string());
                bar.inc(1);
                (i, r)
            })
            .collect()
    });
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let unmade: Vec<(usize, String)> =
        all.iter().filter_map(|(i, r)| r.as_ref().err().map(|e| (*i + 1, e.clone()))).collect();
    let results: Vec<HoldoutResult> = all.into_iter().filter_map(|(_, r)| r.ok()).collect();
    let draws: usize = results.iter().map(|r| r.case.draws).sum::<usize>() + unmade.len() * MAX_DRAWS_PER_CASE;
    let summary = summarize(&results);
    let space = library.header.space();
    let thesis_table = thesis_row(&site, &fixed, args.perturb_others > 0.0);
    let fixed_names: Vec<&str> = Axis::ALL.iter().filter(|a| fixed[a.index()]).map(|&a| axis_flag(a).0).collect();
    let truth_name = if truth == Truth::Full { "full" } else { "reduced" };

    if args.json {
        let cases_json: Vec<serde_json::Value> = results
            .iter()
            .map(|r| {
                let posterior: serde_json::Map<String, serde_json::Value> = Axis::ALL
                    .iter()
                    .filter_map(|&a| {
                        r.posterior[a.index()].map(|(m, lo, hi)| {
                            (
                                a.column_name().to_string(),
                                serde_json::json!({
                                    "median": a.to_clinical(m), "lo90": a.to_clinical(lo), "hi90": a.to_clinical(hi),
                                    "covers_truth": r.covered[a.index()], "width_fraction": r.width_fraction[a.index()],
                                }),
                            )
                        })
                    })
                    .collect();
                serde_json::json!({
                    "case": r.case.label,
                    "draws": r.case.draws,
                    "truth": clinical_json(&r.case.truth),
                    "map_mmhg": r.case.map_mmhg,
                    "co_ml_s": r.case.co_ml_s,
                    "estimate": r.estimate.as_ref().map(clinical_json),
                    "posterior": if posterior.is_empty() { serde_json::Value::Null } else { posterior.into() },
                    "misfit": r.misfit,
                    "errors": r.errors,
                    "median_errors": r.median_errors,
                    "centre_errors": r.centre_errors,
                    "warnings": r.warnings,
                    "failure": r.failure,
                    "wall_s": r.wall_s,
                })
            })
            .collect();
        let out = serde_json::json!({
            "truth": truth_name,
            "site": args.site,
            "fixed": fixed_names,
            "noise_percent": args.noise_percent,
            "drift_mmhg": args.drift_mmhg,
            "perturb_others": args.perturb_others,
            "seed": args.seed,
            "record_beats": RECORD_BEATS,
            "features": features.iter().map(|f| f.name()).collect::<Vec<_>>(),
            "parameters": Axis::ALL.iter().map(|a| a.column_name()).collect::<Vec<_>>(),
            "physics": library.header.physics,
            "library_perturb_others": library.header.perturb_others,
            "cases": cases_json,
            "cases_not_made": unmade.iter().map(|(i, e)| serde_json::json!({"case": i, "reason": e})).collect::<Vec<_>>(),
            "draws": draws,
            "mean_errors": summary.mean_errors,
            "mean_median_errors": summary.mean_median_errors,
            "centre_guess_errors": summary.centre_errors,
            "coverage90": summary.coverage90,
            "median_width90": summary.median_width90,
            "thesis": thesis_table.map(|t| serde_json::json!({"table": t.table, "site": t.site, "fixed": t.fixed, "mean_errors": t.errors})),
            "wall_s": wall,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }

    let mut s = String::new();
    let _ = writeln!(
        s,
        "hold-out self-test: {} truth, {} cases at the {} site ({} draws{}), {} fixed; record {RECORD_BEATS} beats, \
         noise {} % of pulse pressure, drift {} mmHg; other parameters {}; estimated as `estimate` does",
        truth_name,
        results.len(),
        site,
        draws,
        if truth == Truth::Full {
            format!(", initial venous pressure {}–{} mmHg", FULL_TRUTH_PV_RANGE_MMHG.0, FULL_TRUTH_PV_RANGE_MMHG.1)
        } else {
            String::new()
        },
        if fixed_names.is_empty() { "nothing".to_string() } else { fixed_names.join(", ") },
        args.noise_percent,
        args.drift_mmhg,
        if args.perturb_others > 0.0 {
            format!("each ×U[{:.2}, {:.2}]", 1.0 - args.perturb_others, 1.0 + args.perturb_others)
        } else {
            "nominal".to_string()
        },
    );
    if let Some(p) = library.header.perturb_others {
        let _ =
            writeln!(s, "library built with the other parameters within ±{} % (seed {})", 100.0 * p.fraction, p.seed);
    }
    let _ = writeln!(s, "errors |estimated − true| / range (P1 HR, P2 Elv,max, P3 EDV, P4 Ω, P5 CVP, P6 SVR):");
    let _ = write!(s, "{:>6} ", "case");
    for prefix in ["T", "P", "E"] {
        for k in 1..=6 {
            let _ = write!(s, " {:>5}", format!("{prefix}{k}"));
        }
    }
    let _ = writeln!(s, " {:>9}  warnings", "misfit");
    for r in &results {
        let _ = write!(s, "{:>6} ", r.case.label);
        for v in space.dimensionless(&r.case.truth) {
            let _ = write!(s, " {v:>5.2}");
        }
        match &r.estimate {
            Some(e) => {
                for v in space.dimensionless(e) {
                    let _ = write!(s, " {v:>5.2}");
                }
                for v in r.errors {
                    let _ = write!(s, " {}", opt(v, 5, 2));
                }
                let _ = writeln!(s, " {:>9.2e}  {}", r.misfit.unwrap_or(f64::NAN), r.warnings.join(","));
                if r.posterior.iter().any(Option::is_some) {
                    let _ = write!(s, "{:>6}  90 % interval (fraction of range):", "");
                    for a in Axis::ALL {
                        if let Some((_, lo, hi)) = r.posterior[a.index()] {
                            let (x0, x1) = space.range(a);
                            let _ = write!(
                                s,
                                " P{} [{:.2}, {:.2}]{}",
                                a.index() + 1,
                                (lo - x0) / (x1 - x0),
                                (hi - x0) / (x1 - x0),
                                if r.covered[a.index()] == Some(true) { "" } else { "✗" }
                            );
                        }
                    }
                    let _ = writeln!(s);
                }
            }
            None => {
                let _ = writeln!(s, "  {}", r.failure.as_deref().unwrap_or("failed"));
            }
        }
    }
    for (i, why) in &unmade {
        let _ = writeln!(s, "{i:>6}  no case: {why}");
    }
    let row = |s: &mut String, name: &str, values: [Option<f64>; 6]| {
        let _ = write!(s, "{name:<44}");
        for v in values {
            let _ = write!(s, " {}", opt(v, 6, 3));
        }
        let _ = writeln!(s);
    };
    let _ = writeln!(
        s,
        "{:<44} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "mean over cases", "HR", "Elv", "EDV", "Ω", "CVP", "SVR"
    );
    row(&mut s, "|estimated − true| / range", summary.mean_errors);
    if summary.mean_median_errors.iter().any(Option::is_some) {
        row(&mut s, "|posterior median − true| / range", summary.mean_median_errors);
    }
    row(&mut s, "guessing the centre of each range", summary.centre_errors);
    match thesis_table {
        Some(t) => row(&mut s, &format!("thesis Table {} ({}, {} fixed)", t.table, t.site, t.fixed), t.errors),
        None => {
            let _ = writeln!(s, "(the thesis has no table for this site and fixed set)");
        }
    }
    if summary.coverage90.iter().any(Option::is_some) {
        row(&mut s, "90 % interval coverage", summary.coverage90);
        row(&mut s, "90 % interval median width / range", summary.median_width90);
    } else {
        let _ = writeln!(
            s,
            "{:<44} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
            "90 % interval coverage", "–", "–", "–", "–", "–", "–"
        );
        let _ = writeln!(s, "(the estimates carry no posterior: no intervals to cover)");
    }
    let failed = results.iter().filter(|r| r.estimate.is_none()).count();
    let _ = writeln!(
        s,
        "{} case(s) estimated, {failed} failed, {} not made; {:.1} s wall on {} thread(s), {:.2} s per case",
        results.len() - failed,
        unmade.len(),
        wall,
        args.threads,
        wall * args.threads as f64 / count.max(1) as f64
    );
    print!("{s}");
    Ok(ExitCode::SUCCESS)
}
