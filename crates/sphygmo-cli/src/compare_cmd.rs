//! `sphygmo compare --run DIR_A --run DIR_B` (or `compare DIR_A DIR_B`): two runs of `simulate --out` side by side (issue #17): cardiac output, stroke
//! volume, ejection fraction, heart rate, LV volumes, every common site's systolic, diastolic, mean and pulse
//! pressure (mmHg) and mean flow (ml/s), and the waveform markers (PWV, amplification, reverse flow), each with
//! B − A and (B − A)/A; optionally overlay plots of each common site's pressure and flow.
//!
//! It reads only what `simulate` wrote (`summary.json`, `waveforms.csv`); a folder without a readable summary is an
//! error naming the file.

use crate::plot::{line_plot, Panel, Series};
use crate::waveform_csv::Waveforms;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args)]
pub struct CompareArgs {
    /// A run's folder (`simulate --out DIR`), given twice: `--run A --run B`, A the baseline.
    #[arg(long = "run", value_name = "DIR", conflicts_with = "dirs")]
    pub run: Vec<PathBuf>,
    /// The two runs' folders as positional arguments, A then B (the older spelling, kept as an alias).
    #[arg(value_name = "DIR", num_args = 0..=2)]
    pub dirs: Vec<PathBuf>,
    /// Print JSON: {"a", "b", "rows": [{quantity, unit, a, b, difference, relative}]}.
    #[arg(long)]
    pub json: bool,
    /// Write overlay plots (PNG and SVG) of each common site's pressure and flow, A against B, into this folder.
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
}

impl CompareArgs {
    /// The two runs, A then B, by either spelling.
    fn runs(&self) -> Result<(&Path, &Path)> {
        let given = if self.run.is_empty() { &self.dirs } else { &self.run };
        match given.as_slice() {
            [a, b] => Ok((a.as_path(), b.as_path())),
            other => {
                bail!("compare needs two runs' folders, `--run A --run B` (or `compare A B`); got {}", other.len())
            }
        }
    }
}

/// One compared quantity.
#[derive(Debug, Clone, serde::Serialize)]
struct Row {
    quantity: String,
    unit: &'static str,
    a: f64,
    b: f64,
    difference: f64,
    /// (B − A)/|A|; none where A is zero.
    relative: Option<f64>,
}

/// The whole-run quantities of summary.json: key, label, unit.
const RUN_QUANTITIES: [(&str, &str, &str); 7] = [
    ("cardiac_output_l_min", "cardiac output", "L/min"),
    ("stroke_volume_ml", "stroke volume", "ml"),
    ("ejection_fraction", "ejection fraction", "1"),
    ("heart_rate_bpm", "heart rate", "bpm"),
    ("lv_edv_ml", "LV end-diastolic volume", "ml"),
    ("lv_esv_ml", "LV end-systolic volume", "ml"),
    ("mean_venous_pressure_mmhg", "mean venous pressure", "mmHg"),
];

/// A site's quantities: key, label, unit.
const SITE_QUANTITIES: [(&str, &str, &str); 5] = [
    ("systolic_mmhg", "systolic", "mmHg"),
    ("diastolic_mmhg", "diastolic", "mmHg"),
    ("mean_mmhg", "mean", "mmHg"),
    ("pulse_pressure_mmhg", "pulse pressure", "mmHg"),
    ("mean_flow_ml_s", "mean flow", "ml/s"),
];

/// The markers `simulate` writes under `waveform_markers`: key, label, unit.
const MARKER_QUANTITIES: [(&str, &str, &str); 6] = [
    ("carotid_femoral_pwv_m_s", "carotid-femoral PWV", "m/s"),
    ("brachial_minus_root_systolic_mmhg", "brachial - root systolic", "mmHg"),
    ("brachial_pp_amplification", "brachial/root pulse pressure", "1"),
    ("brachial_reverse_flow_ms", "brachial reverse flow", "ms"),
    ("carotid_second_peak_prominence", "carotid 2nd systolic peak", "1"),
    ("radial_augmentation_index", "radial augmentation index", "1"),
];

fn read_summary(dir: &Path) -> Result<Value> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!("{}: cannot read it (a folder written by `sphygmo simulate --out`?)", path.display())
    })?;
    let v: Value =
        serde_json::from_str(&text).with_context(|| format!("{}: not a summary.json of `simulate`", path.display()))?;
    if !v.get("sites").is_some_and(Value::is_object) {
        bail!("{}: has no `sites` table: not a summary.json of `simulate`", path.display());
    }
    Ok(v)
}

fn row(quantity: String, unit: &'static str, a: f64, b: f64) -> Row {
    let difference = b - a;
    Row { quantity, unit, a, b, difference, relative: (a != 0.0).then(|| difference / a.abs()) }
}

/// The rows: the run's quantities, each common site's, then the markers both runs have.
fn rows(a: &Value, b: &Value) -> Vec<Row> {
    let num = |v: &Value, k: &str| v.get(k).and_then(Value::as_f64);
    let mut out = Vec::new();
    for (key, label, unit) in RUN_QUANTITIES {
        if let (Some(x), Some(y)) = (num(a, key), num(b, key)) {
            out.push(row(label.to_string(), unit, x, y));
        }
    }
    let (sa, sb) = (&a["sites"], &b["sites"]);
    for (site, qa) in sa.as_object().into_iter().flatten() {
        let Some(qb) = sb.get(site) else { continue };
        for (key, label, unit) in SITE_QUANTITIES {
            if let (Some(x), Some(y)) = (num(qa, key), num(qb, key)) {
                out.push(row(format!("{site} {label}"), unit, x, y));
            }
        }
    }
    let (ma, mb) = (&a["waveform_markers"], &b["waveform_markers"]);
    for (key, label, unit) in MARKER_QUANTITIES {
        if let (Some(x), Some(y)) = (num(ma, key), num(mb, key)) {
            out.push(row(label.to_string(), unit, x, y));
        }
    }
    out
}

pub fn run(args: CompareArgs) -> Result<ExitCode> {
    let (dir_a, dir_b) = args.runs()?;
    let (a, b) = (read_summary(dir_a)?, read_summary(dir_b)?);
    let rows = rows(&a, &b);
    if rows.is_empty() {
        bail!("{} and {}: no quantity in common to compare", dir_a.display(), dir_b.display());
    }
    let mut o = String::new();
    if args.json {
        let doc = serde_json::json!({
            "a": dir_a.display().to_string(),
            "b": dir_b.display().to_string(),
            "rows": rows,
        });
        let _ = writeln!(o, "{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let _ = writeln!(o, "A = {}, B = {}", dir_a.display(), dir_b.display());
        let _ =
            writeln!(o, "{:<40} {:>6} {:>11} {:>11} {:>11} {:>9}", "quantity", "unit", "A", "B", "B - A", "B/A - 1");
        for r in &rows {
            let rel = r.relative.map_or("-".to_string(), |x| format!("{:+.2} %", 100.0 * x));
            let _ = writeln!(
                o,
                "{:<40} {:>6} {:>11.3} {:>11.3} {:>+11.3} {:>9}",
                r.quantity, r.unit, r.a, r.b, r.difference, rel
            );
        }
    }
    if let Some(dir) = &args.plot {
        let written = overlay_plots(dir_a, dir_b, &a, dir)?;
        if !args.json {
            let _ = writeln!(o, "wrote {} plot files into {}", written, dir.display());
        }
    }
    print!("{o}");
    Ok(ExitCode::SUCCESS)
}

/// Pressure and flow of each common site, A and B on the same axes (time from the start of systole).
fn overlay_plots(dir_a: &Path, dir_b: &Path, a: &Value, out: &Path) -> Result<usize> {
    let (wa, wb) = (Waveforms::read(&dir_a.join("waveforms.csv"))?, Waveforms::read(&dir_b.join("waveforms.csv"))?);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    // As written: one periodic beat each (not repeated as `column` repeats it for the beat detectors).
    let (ta, tb) = (wa.raw_column("time_s")?, wb.raw_column("time_s")?);
    let mut written = 0;
    for site in a["sites"].as_object().into_iter().flatten().map(|(s, _)| s) {
        let prefix = sphygmo::network::column_prefix(site);
        let (p, q) = (format!("{prefix}_pressure_mmhg"), format!("{prefix}_flow_ml_s"));
        if !(wa.has(&p) && wb.has(&p) && wa.has(&q) && wb.has(&q)) {
            continue;
        }
        let panels = [
            Panel::new(
                "pressure (mmHg)",
                vec![
                    Series::line("A", ta.clone(), wa.raw_column(&p)?),
                    Series::line("B", tb.clone(), wb.raw_column(&p)?),
                ],
            ),
            Panel::new(
                "flow (ml/s)",
                vec![
                    Series::line("A", ta.clone(), wa.raw_column(&q)?),
                    Series::line("B", tb.clone(), wb.raw_column(&q)?),
                ],
            ),
        ];
        line_plot(&out.join(format!("compare_{prefix}")), &format!("{site}: A against B"), "time (s)", &panels)?;
        written += 2;
    }
    Ok(written)
}
