//! `sphygmo selftest`: the self-test of Section 4.5.4. Cases are simulated with the library's own model and
//! physics, their features read at one site or several (`--site` repeated: every feature of `--features` at each
//! site; shape and velocity features too, issue #16) and inverted through the library's surrogates; the errors
//! |estimated − true| / range are printed per case and per parameter, beside the thesis's Tables 4.12–4.14, with the
//! surrogates' own feature errors at the true parameters (Table 4.10).

use crate::estimate_cmd::{axis_by_flag, axis_flag, EstimationArgs};
use crate::library_cmd::{library_network, load_library};
use crate::network_cmd::NetworkArg;
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::estimate::inversion::{Feature, Observable, Surrogates};
use sphygmo::estimate::selftest::{
    mean_errors, random_cases, run_case, surrogate_errors, thesis_cases, thesis_result, CaseResult, SelfTestSetup,
    THESIS_SURROGATE_ERRORS_PERCENT,
};
use sphygmo::estimate::{Axis, EstimationPoint, ScreeningCriteria};
use sphygmo::solver::Parameters;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Args)]
pub struct SelftestArgs {
    /// The library directory (`sphygmo library build`).
    #[arg(long, value_name = "DIR")]
    pub library: PathBuf,
    #[command(flatten)]
    pub network: NetworkArg,
    /// `thesis` (the 19 cases of Table 4.7) or a number N of random points of the physiological space (default:
    /// `thesis` with --truth reduced, 20 with --truth full).
    #[arg(long, value_name = "thesis|N")]
    pub cases: Option<String>,
    /// The model that makes the cases: `reduced`, the library's own (the optimistic case of Section 4.5.4), or
    /// `full`, the closed-loop model as `simulate` runs it, with EDV read as the LV's end-diastolic volume and CVP
    /// as the last beat's mean venous pressure.
    #[arg(long, value_enum, default_value_t = TruthArg::Reduced)]
    pub truth: TruthArg,
    /// White noise added to each case's record (8 beats of its periodic beat): standard deviation P % of the
    /// pulse pressure per sample.
    #[arg(long, default_value_t = 0.0, value_name = "P", value_parser = parse_noise_percent)]
    pub noise_percent: f64,
    /// A linear baseline drift of D mmHg over the record.
    #[arg(long, default_value_t = 0.0, value_name = "D", value_parser = parse_drift_mmhg)]
    pub drift_mmhg: f64,
    /// Multiply each of the other (non-estimated) parameters of Table 4.1 by a factor uniform in [1 − F, 1 + F]
    /// per case (the thesis's Tables 4.15–4.17 protocol).
    #[arg(long, default_value_t = 0.0, value_name = "F", value_parser = parse_fraction)]
    pub perturb_others: f64,
    /// Seed of the random cases.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A site whose pressure (and, for velocity features, velocity) is read; repeat it for several sites at once
    /// (e.g. `--site radial --site carotid`): every feature of `--features` is matched at every site.
    #[arg(long = "site", default_value = "radial", value_name = "SITE")]
    pub site: Vec<String>,
    /// Set one of the other (non-estimated) parameters of the simulated cases, NAME=VALUE in clinical units
    /// (repeatable; `simulate --list-params` lists the 27 of Table 4.1): the truth then differs from the library's
    /// model in that parameter, as in the thesis's Tables 4.15–4.17.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Parameters held at their true values, comma-separated: hr, elv_max, edv, omega, cvp, svr (the thesis: cvp;
    /// the column names hr_bpm, elv_max_mmhg_ml, ... and the old elv_max_dyn_cm5 are accepted too).
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub fix: Vec<String>,
    #[command(flatten)]
    pub common: EstimationArgs,
    /// Cases run at a time (std threads).
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub threads: usize,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

fn parse_bounded(text: &str, what: &str, max: f64) -> Result<f64, String> {
    let v: f64 = text.trim().parse().map_err(|_| format!("`{text}` is not a number"))?;
    if !v.is_finite() || !(0.0..=max).contains(&v) {
        return Err(format!("{what} must be a finite number in [0, {max}], got {text}"));
    }
    Ok(v)
}

/// `--noise-percent P`: 0–50 % of the pulse pressure.
pub(crate) fn parse_noise_percent(text: &str) -> Result<f64, String> {
    parse_bounded(text, "the noise (% of the pulse pressure)", 50.0)
}

/// `--drift-mmhg D`: 0–100 mmHg.
pub(crate) fn parse_drift_mmhg(text: &str) -> Result<f64, String> {
    parse_bounded(text, "the drift (mmHg)", 100.0)
}

/// `--perturb-others F`: a fraction in [0, 1] (each parameter ×U[1 − F, 1 + F]).
pub(crate) fn parse_fraction(text: &str) -> Result<f64, String> {
    parse_bounded(text, "the perturbation fraction F", 1.0)
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TruthArg {
    Reduced,
    Full,
}

impl SelftestArgs {
    /// Whether the hold-out path runs (any of the new modes): cases estimated from a record as `estimate` does.
    fn holdout(&self) -> bool {
        self.truth == TruthArg::Full
            || self.noise_percent != 0.0
            || self.drift_mmhg != 0.0
            || self.perturb_others != 0.0
    }
}

/// A point as JSON in clinical units, keyed by the column names (`elv_max_mmhg_ml`, `omega_percent`, ...).
pub(crate) fn clinical_json(p: &EstimationPoint) -> serde_json::Value {
    p.clinical().into_iter().map(|(name, v)| (name.to_string(), serde_json::json!(v))).collect()
}

pub(crate) fn opt(v: Option<f64>, width: usize, decimals: usize) -> String {
    match v {
        Some(v) => format!("{v:>width$.decimals$}"),
        None => format!("{:>width$}", "-"),
    }
}

/// Every feature at every site, sites in the order given; a site given twice is an error.
pub fn observables_at(sites: &[String], features: &[Feature]) -> Result<Vec<Observable>> {
    let mut out = Vec::new();
    for (i, site) in sites.iter().enumerate() {
        if sites[..i].contains(site) {
            bail!("--site `{site}` is given twice");
        }
        out.extend(features.iter().map(|&f| Observable::new(site, f)));
    }
    Ok(out)
}

pub fn run(args: SelftestArgs) -> Result<ExitCode> {
    if args.threads == 0 || args.threads > 256 {
        bail!("--threads must lie in 1..=256, got {}", args.threads);
    }
    let library = load_library(&args.library)?;
    let net = library_network(&args.network, &library)?;
    let mut base = Parameters::nominal(&net);
    for assignment in &args.set {
        base.set_from_str(assignment).with_context(|| format!("--set {assignment}"))?;
    }
    let features = args.common.features()?;
    let mut fixed = [false; 6];
    for name in args.fix.iter().filter(|s| !s.trim().is_empty()) {
        fixed[axis_by_flag(name).with_context(|| format!("--fix {name}"))?.index()] = true;
    }
    let space = library.header.space();
    if args.holdout() {
        return crate::holdout_cmd::run(&args, &library, &net, &base, fixed, features);
    }
    let cases = match args.cases.as_deref().unwrap_or("thesis").trim() {
        "thesis" => thesis_cases(),
        n => {
            let n: usize = n.parse().with_context(|| format!("--cases `{n}` is neither `thesis` nor a number"))?;
            if n == 0 || n > 10_000 {
                bail!("--cases must be `thesis` or 1..=10000");
            }
            let criteria = ScreeningCriteria::new(library.header.map_range_mmhg, library.header.co_range_ml_s)?;
            let c = random_cases(&net, &base, &space, criteria, n, args.seed);
            if c.len() < n {
                bail!("found only {} physiological points of {n} in {} draws", c.len(), 200 * n);
            }
            c
        }
    };
    let build_started = Instant::now();
    let observables = observables_at(&args.site, &features)?;
    let surrogates = Surrogates::build_observables(&library, &observables, args.common.shepard())?;
    let build_s = build_started.elapsed().as_secs_f64();
    let setup = SelfTestSetup {
        network: &net,
        base: &base,
        physics: library.header.physics,
        features: library.header.features.options(),
        surrogates: &surrogates,
        fixed,
        inversion: args.common.inversion()?,
    };
    let bar = ProgressBar::new(cases.len() as u64);
    bar.set_style(ProgressStyle::with_template("{spinner} case {pos}/{len} [{elapsed} / eta {eta}]").expect("valid"));
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<(usize, CaseResult)>> = Mutex::new(Vec::new());
    let started = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..args.threads {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some(case) = cases.get(i) else { break };
                let r = run_case(&setup, case);
                bar.inc(1);
                results.lock().expect("not poisoned").push((i, r));
            });
        }
    });
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let mut results = results.into_inner().expect("not poisoned");
    results.sort_by_key(|(i, _)| *i);
    let results: Vec<CaseResult> = results.into_iter().map(|(_, r)| r).collect();
    let means = mean_errors(&results);
    let surrogate = surrogate_errors(&results);
    let site = args.site.join("+");
    let thesis = thesis_result(&site, &fixed);
    let fixed_names: Vec<&str> = Axis::ALL.iter().filter(|a| fixed[a.index()]).map(|&a| axis_flag(a).0).collect();

    if args.json {
        let cases_json: Vec<serde_json::Value> = results
            .iter()
            .map(|r| {
                serde_json::json!({
                    "case": r.case.label,
                    "truth": clinical_json(&r.case.truth),
                    "estimate": r.estimate.as_ref().map(|e| clinical_json(&e.point)),
                    "misfit": r.estimate.as_ref().map(|e| e.misfit),
                    "errors": r.errors,
                    "simulated_features": r.simulated,
                    "surrogate_features": r.surrogate,
                    "failure": r.failure,
                    "wall_s": r.wall_s,
                })
            })
            .collect();
        let out = serde_json::json!({
            "site": site,
            "sites": args.site,
            "fixed": fixed_names,
            "features": features.iter().map(|f| f.name()).collect::<Vec<_>>(),
            "observables": observables.iter().map(|o| o.to_string()).collect::<Vec<_>>(),
            "parameters": Axis::ALL.iter().map(|a| a.column_name()).collect::<Vec<_>>(),
            "library_runs": surrogates.runs(),
            "physics": library.header.physics,
            "cases": cases_json,
            "mean_errors": means,
            "thesis": thesis.map(|t| serde_json::json!({"table": t.table, "mean_errors": t.errors})),
            "surrogate_mean_relative_errors": observables.iter().zip(&surrogate).map(|(o, e)| (o.to_string(), serde_json::json!(e))).collect::<serde_json::Map<_, _>>(),
            "wall_s": wall,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(ExitCode::SUCCESS);
    }

    let mut s = String::new();
    let _ = writeln!(
        s,
        "self-test: {} cases at the {} site, {} fixed; features {}; surrogates from {} library runs ({} nodal \
         fits stabilized; {:.2} s), {:?} friction, {:?} wall",
        results.len(),
        site,
        if fixed_names.is_empty() { "nothing".to_string() } else { fixed_names.join(", ") },
        features.iter().map(|f| f.name()).collect::<Vec<_>>().join(", "),
        surrogates.runs(),
        surrogates.stabilized_nodes(),
        build_s,
        library.header.physics.friction,
        library.header.physics.wall
    );
    let _ = writeln!(s, "errors |estimated − true| / range (P1 HR, P2 Elv,max, P3 EDV, P4 Ω, P5 CVP, P6 SVR):");
    let _ = write!(s, "{:>5} ", "case");
    for k in 1..=6 {
        let _ = write!(s, " {:>5}", format!("T{k}"));
    }
    for k in 1..=6 {
        let _ = write!(s, " {:>5}", format!("P{k}"));
    }
    for k in 1..=6 {
        let _ = write!(s, " {:>5}", format!("E{k}"));
    }
    let _ = writeln!(s, " {:>9}", "misfit");
    for r in &results {
        let t = space.dimensionless(&r.case.truth);
        let _ = write!(s, "{:>5} ", r.case.label);
        for v in t {
            let _ = write!(s, " {v:>5.2}");
        }
        match &r.estimate {
            Some(e) => {
                for v in space.dimensionless(&e.point) {
                    let _ = write!(s, " {v:>5.2}");
                }
                for v in r.errors {
                    let _ = write!(s, " {}", opt(v, 5, 2));
                }
                let _ = writeln!(s, " {:>9.2e}", e.misfit);
            }
            None => {
                let _ = writeln!(s, "  {}", r.failure.as_deref().unwrap_or("failed"));
            }
        }
    }
    let _ = write!(s, "{:>5} {:>71}", "mean", "");
    for v in means {
        let _ = write!(s, " {}", opt(v, 5, 3));
    }
    let _ = writeln!(s);
    match thesis {
        Some(t) => {
            let _ = write!(s, "{:>5} {:>71}", "thesis", format!("Table {} ({} pressure)", t.table, t.site));
            for v in t.errors {
                let _ = write!(s, " {}", opt(v, 5, 3));
            }
            let _ = writeln!(s);
        }
        None => {
            let _ = writeln!(s, "(the thesis has no table for this site and fixed set)");
        }
    }
    let _ = writeln!(
        s,
        "surrogate accuracy at the true parameters, mean |surrogate − simulated| / simulated (Table 4.10):"
    );
    for (o, e) in observables.iter().zip(&surrogate) {
        let thesis = THESIS_SURROGATE_ERRORS_PERCENT
            .iter()
            .find(|(n, _)| *n == o.feature.name() && args.site.len() == 1)
            .map(|(_, v)| *v);
        let _ = writeln!(
            s,
            "  {:<30} {:>7}%   thesis {}",
            o.to_string(),
            e.map_or("-".into(), |e| format!("{:.2}", 100.0 * e)),
            thesis.map_or("-".into(), |v| format!("{v:.1}%"))
        );
    }
    let outside = results.iter().filter(|r| r.surrogate.is_none()).count();
    if outside > 0 {
        let _ = writeln!(s, "  ({outside} case(s) lie outside the surrogates' support at their true parameters)");
    }
    let failed = results.iter().filter(|r| r.estimate.is_none()).count();
    let _ = writeln!(
        s,
        "{} case(s) estimated, {failed} failed; {:.1} s wall on {} thread(s), {:.2} s per case",
        results.len() - failed,
        wall,
        args.threads,
        results.iter().map(|r| r.wall_s).sum::<f64>() / results.len().max(1) as f64
    );
    print!("{s}");
    Ok(ExitCode::SUCCESS)
}
