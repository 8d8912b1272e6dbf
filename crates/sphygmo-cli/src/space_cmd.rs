//! `sphygmo space`: the physiological parameter space of Section 4.4: a grid over the six estimation parameters,
//! each point run to its steady state in the reduced lumped circulation, the physiological points kept. The space
//! and screening start from a named preset (`--space physiological`, the default, or `thesis`; see
//! `sphygmo::estimate::SpacePreset`).

use crate::network_cmd::NetworkArg;
use crate::output::{check_file_target, write_atomic};
use crate::plot::{scatter_grid, ScatterCell};
use crate::simulate_cmd::parameters_from;
use anyhow::{bail, Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use sphygmo::estimate::{screen, Axis, Grid, ParameterSpace, ScreenedPoint, ScreeningCriteria, SpacePreset};
use sphygmo::solver::LumpedOptions;
use sphygmo::units::{cgs_to_pru, ml_s_to_l_min};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Args)]
pub struct SpaceArgs {
    #[command(flatten)]
    pub network: NetworkArg,
    #[command(flatten)]
    pub screened: ScreenedSpaceArgs,
    /// Set one of the other (fixed) model parameters, NAME=VALUE in clinical units (see `simulate --list-params`).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Write the kept points here as CSV: index, the six parameters in clinical units (hr_bpm, elv_max_mmhg_ml,
    /// edv_ml, omega_percent, cvp_mmhg, svr_pru), map_mmhg, co_ml_s, co_l_min, stroke_volume_ml.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also write the kept points' pairwise projections as PNG and SVG beside the CSV (needs --out).
    #[arg(long)]
    pub plot: bool,
}

/// The screened space of Section 4.4, as `space` and `library build` take it: a named preset, the grid, and
/// overrides of the preset's screening criteria and axes' ranges.
#[derive(Args)]
pub struct ScreenedSpaceArgs {
    /// The space and screening to start from. physiological (the default; normotensive and hypertensive adults):
    /// hr 40–110 bpm, elv_max 0.75–11.25 mmHg/ml, edv 50–200 ml, omega 30–60 %, cvp 0–20 mmHg, svr 0.5–2.5 PRU;
    /// MAP 50–140 mmHg, CO 41.67–150 ml/s (2.5–9 L/min). thesis (Section 4.4 exactly): hr 40–110 bpm, elv_max
    /// 0.75–11.25 mmHg/ml (1000–15000 dyn/cm⁵), edv 30–120 ml, omega 30–60 %, cvp 0–30 mmHg, svr 0.5–2 PRU; MAP
    /// 50–90 mmHg, CO 50–110 ml/s. --axis, --map-range and --co-range override the preset's values.
    #[arg(long = "space", default_value = "physiological", value_name = "PRESET",
          value_parser = ["physiological", "thesis"])]
    pub space_preset: String,
    /// Grid points per axis, endpoints included (2–16); 4 gives the thesis's 4⁶ = 4096 points.
    #[arg(long, default_value_t = 4, value_name = "N")]
    pub grid: usize,
    /// Keep points whose mean aortic root pressure lies in MIN,MAX (mmHg); default the preset's (physiological
    /// 50,140; thesis 50,90).
    #[arg(long, value_name = "MIN,MAX")]
    pub map_range: Option<String>,
    /// Keep points whose cardiac output lies in MIN,MAX (ml/s); default the preset's (physiological
    /// 41.67,150 = 2.5–9 L/min; thesis 50,110).
    #[arg(long, value_name = "MIN,MAX")]
    pub co_range: Option<String>,
    /// Override an axis's range of the preset, AXIS=MIN,MAX, in clinical units: hr (bpm), elv_max (mmHg/ml),
    /// edv (ml), omega (% of the cycle), cvp (mmHg), svr (PRU = mmHg·s/ml); repeatable (see --space for each
    /// preset's ranges). The column names (hr_bpm, elv_max_mmhg_ml, edv_ml, omega_percent, cvp_mmhg, svr_pru) are
    /// accepted too, and the old elv_max_dyn_cm5 with MIN,MAX in dyn/cm⁵.
    #[arg(long = "axis", value_name = "AXIS=MIN,MAX")]
    pub axes: Vec<String>,
}

impl ScreenedSpaceArgs {
    /// Whether --axis, --map-range or --co-range change the preset.
    pub fn overridden(&self) -> bool {
        !self.axes.is_empty() || self.map_range.is_some() || self.co_range.is_some()
    }

    /// The preset named by --space.
    pub fn preset(&self) -> Result<SpacePreset> {
        Ok(SpacePreset::parse(&self.space_preset).context("--space")?)
    }

    /// The parameter space, its grid and the screening criteria, checked.
    pub fn resolve(&self) -> Result<(ParameterSpace, Grid, ScreeningCriteria)> {
        let preset = self.preset()?;
        let space = space_from(preset.space(), &self.axes)?;
        let grid = space.grid(self.grid).context("--grid")?;
        let given = preset.criteria();
        let criteria = ScreeningCriteria::new(
            self.map_range.as_deref().map(|t| parse_pair(t, "--map-range")).transpose()?.unwrap_or(given.map_mmhg),
            self.co_range.as_deref().map(|t| parse_pair(t, "--co-range")).transpose()?.unwrap_or(given.co_ml_s),
        )?;
        Ok((space, grid, criteria))
    }
}

/// `MIN,MAX` as two numbers with MIN < MAX.
fn parse_pair(text: &str, what: &str) -> Result<(f64, f64)> {
    let (a, b) = text.split_once(',').with_context(|| format!("{what} `{text}` is not MIN,MAX"))?;
    let parse = |s: &str| s.trim().parse::<f64>().with_context(|| format!("{what} `{text}`: `{s}` is not a number"));
    let (a, b) = (parse(a)?, parse(b)?);
    if !(a.is_finite() && b.is_finite() && a < b) {
        bail!("{what} `{text}`: needs finite MIN < MAX");
    }
    Ok((a, b))
}

/// The CSV's name for an axis, with its clinical unit.
fn column(axis: Axis) -> &'static str {
    axis.column_name()
}

/// An axis value in its clinical unit.
fn shown(axis: Axis, value: f64) -> f64 {
    axis.to_clinical(value)
}

fn shown_range(space: &ParameterSpace, axis: Axis) -> (f64, f64) {
    let (lo, hi) = space.range(axis);
    (shown(axis, lo), shown(axis, hi))
}

/// `preset` with the `--axis` overrides.
fn space_from(preset: ParameterSpace, overrides: &[String]) -> Result<ParameterSpace> {
    let mut ranges: [(f64, f64); 6] = std::array::from_fn(|k| preset.range(Axis::ALL[k]));
    for o in overrides {
        let (name, pair) = o.split_once('=').with_context(|| format!("--axis `{o}` is not AXIS=MIN,MAX"))?;
        let (lo, hi) = parse_pair(pair, &format!("--axis {}", name.trim()))?;
        let (axis, lo) = Axis::parse_user_value(name, lo).with_context(|| format!("--axis `{o}`"))?;
        let (_, hi) = Axis::parse_user_value(name, hi).with_context(|| format!("--axis `{o}`"))?;
        ranges[axis.index()] = (lo, hi);
    }
    Ok(ParameterSpace::new(ranges)?)
}

fn csv(kept: &[ScreenedPoint]) -> String {
    let mut out = String::from("index");
    for a in Axis::ALL {
        out.push(',');
        out.push_str(column(a));
    }
    out.push_str(",map_mmhg,co_ml_s,co_l_min,stroke_volume_ml\n");
    for k in kept {
        let _ = write!(out, "{}", k.index);
        for a in Axis::ALL {
            let v = k.point.get(a);
            let _ = write!(out, ",{}", shown(a, v));
        }
        let _ = writeln!(
            out,
            ",{:.4},{:.4},{:.5},{:.4}",
            k.map_mmhg,
            k.co_ml_s,
            ml_s_to_l_min(k.co_ml_s),
            k.stroke_volume_ml
        );
    }
    out
}

/// A value with at most `decimals` decimals and no trailing zeros, for labels (23.3333 bpm, 0.5 PRU at 4).
pub(crate) fn round_sig(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// How many kept points sit at each node of each axis.
fn distribution(kept: &[ScreenedPoint], grid: &sphygmo::estimate::Grid) -> String {
    let mut s = String::new();
    for a in Axis::ALL {
        let mut counts = vec![0usize; grid.points_per_axis()];
        for k in kept {
            counts[grid.coordinates(k.index)[a.index()]] += 1;
        }
        let cells: Vec<String> = (0..grid.points_per_axis())
            .map(|j| format!("{}: {}", round_sig(shown(a, grid.node(a, j)), 4), counts[j]))
            .collect();
        let _ = writeln!(s, "  {:<16} {}", column(a), cells.join("  "));
    }
    s
}

fn plot(path: &Path, kept: &[ScreenedPoint], space: &ParameterSpace, title: &str) -> Result<[PathBuf; 2]> {
    let mut cells = Vec::new();
    for (i, &ax) in Axis::ALL.iter().enumerate() {
        for &ay in &Axis::ALL[i + 1..] {
            let mut counts: BTreeMap<(u64, u64), (f64, f64, f64)> = BTreeMap::new();
            for k in kept {
                let (x, y) = (shown(ax, k.point.get(ax)), shown(ay, k.point.get(ay)));
                counts.entry((x.to_bits(), y.to_bits())).or_insert((x, y, 0.0)).2 += 1.0;
            }
            let unit = |a: Axis| a.clinical_unit();
            cells.push(ScatterCell {
                x_label: format!("{} ({})", column(ax), unit(ax)),
                y_label: format!("{} ({})", column(ay), unit(ay)),
                points: counts.into_values().collect(),
                x_range: Some(shown_range(space, ax)),
                y_range: Some(shown_range(space, ay)),
            });
        }
    }
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "space".into());
    scatter_grid(&path.with_file_name(format!("{stem}_projections")), title, &cells, 5)
}

pub fn run(args: SpaceArgs) -> Result<ExitCode> {
    if args.plot && args.out.is_none() {
        bail!("--plot needs --out FILE: the plots are written beside the CSV");
    }
    if let Some(path) = &args.out {
        check_file_target(path, "--out", &args.network.network.iter().map(|p| p.as_path()).collect::<Vec<_>>())?;
    }
    let net = args.network.load()?;
    let base = parameters_from(&net, &args.set)?;
    let (space, grid, criteria) = args.screened.resolve()?;
    let bar = ProgressBar::new(grid.len() as u64);
    bar.set_style(ProgressStyle::with_template("{spinner} {pos}/{len} points [{elapsed}]").expect("valid template"));
    let started = Instant::now();
    println!(
        "space: {} preset{}",
        args.screened.preset()?,
        if args.screened.overridden() { ", overridden" } else { "" }
    );
    let result = screen(&net, &base, &grid, criteria, &LumpedOptions::default(), &|| bar.inc(1));
    bar.finish_and_clear();
    let screening = result.context("the screening cannot run")?;
    let wall = started.elapsed().as_secs_f64();
    let kept = screening.kept();
    println!(
        "kept {} of {} grid points ({} per axis) with MAP {}–{} mmHg and CO {}–{} ml/s; {:.2} s wall on {} threads \
         ({:.2} ms per point per thread)",
        kept.len(),
        grid.len(),
        grid.points_per_axis(),
        criteria.map_mmhg.0,
        criteria.map_mmhg.1,
        criteria.co_ml_s.0,
        criteria.co_ml_s.1,
        wall,
        rayon::current_num_threads(),
        1e3 * wall * rayon::current_num_threads() as f64 / grid.len() as f64
    );
    if screening.not_converged() + screening.failed() > 0 {
        println!("{} points did not reach a steady state, {} failed", screening.not_converged(), screening.failed());
    }
    println!(
        "reduced lumped circulation: the ventricle starts each beat at EDV, the arteries drain to CVP; SVR maps to \
         svr_scale = SVR / {:.4} PRU (the network's peripheral resistance)",
        cgs_to_pru(net.peripheral_resistance_cgs())
    );
    println!("kept points per grid node:");
    print!("{}", distribution(&kept, &grid));
    if let Some(path) = &args.out {
        write_atomic(path, csv(&kept).as_bytes())?;
        println!("wrote {}", path.display());
        if args.plot {
            if kept.is_empty() {
                bail!("no point was kept: nothing to plot");
            }
            let title = format!("{} kept points of the {}-point grid: pairwise projections", kept.len(), grid.len());
            let [png, svg] = plot(path, &kept, &space, &title)?;
            println!("wrote {} and {}", png.display(), svg.display());
        }
    }
    Ok(ExitCode::SUCCESS)
}
