//! `simulate --report`: one self-contained HTML page per run (`report.html` in the run's `--out` folder). It holds
//! the network's identity (its name, where the description came from, and the SHA-256 of the description's text,
//! the same hash the folder's manifest records), the command line, the summary table in clinical units (run
//! quantities, then systolic, diastolic, mean and pulse pressure and mean flow at every site), the notes the run
//! printed (waveform markers, the foot-to-foot delay, the preset), the plots inline as SVG with a caption each, and
//! every parameter with its unit and meaning, then the model's settings. Nothing in it is fetched: no script, no
//! external stylesheet, image or font (the SVGs' text falls back on the viewer's sans-serif font). Every piece of
//! text put into it is escaped ([`escape`]); the SVGs come from plotters, which escapes its own text. The page is
//! written into the run's output set, so it appears together with the other files or not at all.

use crate::output::InputRecord;
use anyhow::{anyhow, Result};
use sphygmo::network::NetworkDescription;
use sphygmo::solver::PARAMETERS;
use sphygmo::RunSummary;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The report's file name in the output folder.
pub const REPORT: &str = "report.html";

/// What a run's report is made of.
pub struct RunReport<'a> {
    pub network: &'a NetworkDescription,
    /// The description as the manifest records it (its path or the embedded standard case, and its SHA-256).
    pub network_input: &'a InputRecord,
    pub command: &'a str,
    pub summary: &'a RunSummary,
    /// Lines the run printed beside its table.
    pub notes: &'a [String],
    /// The model's settings as (name, value), in the words of the command line.
    pub settings: &'a [(String, String)],
    /// Each plot's caption and its PNG and SVG files (the SVG is inlined).
    pub plots: &'a [(String, [PathBuf; 2])],
}

/// Text made safe to put into HTML, as element content or inside a quoted attribute.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// The `<svg>` element of an SVG document, without any XML prolog before it.
fn svg_element(document: &str) -> Result<&str> {
    let start = document.find("<svg").ok_or_else(|| anyhow!("not an SVG document"))?;
    let end = document.rfind("</svg>").ok_or_else(|| anyhow!("an SVG document without its end"))? + "</svg>".len();
    Ok(&document[start..end])
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1300px;padding:0 1em;color:#222}\
h1{font-size:1.6em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:.5em 0}th,td{padding:.2em .7em;border-bottom:1px solid #e4e4e4}\
th{text-align:left}td.num{text-align:right;font-variant-numeric:tabular-nums}\
code{font-size:.9em;word-break:break-all}figure{margin:1.5em 0}figure svg{max-width:100%;height:auto}\
figcaption{color:#444;font-size:.95em}.bad{color:#b00;font-weight:bold}";

fn row(out: &mut String, cells: &[(&str, bool)]) {
    out.push_str("<tr>");
    for (i, (text, numeric)) in cells.iter().enumerate() {
        let tag = if i == 0 { "th" } else { "td" };
        let class = if *numeric { " class=\"num\"" } else { "" };
        let _ = write!(out, "<{tag}{class}>{}</{tag}>", escape(text));
    }
    out.push_str("</tr>\n");
}

fn number(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "not known".into()
    }
}

/// The whole page.
pub fn run_report(r: &RunReport) -> Result<String> {
    let s = r.summary;
    let name = &r.network.name;
    let mut o = String::new();
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>sphygmo report: {}</title>\n\
         <style>{STYLE}</style>\n</head>\n<body>\n<h1>sphygmo simulate: {}</h1>\n",
        escape(name),
        escape(name)
    );
    if !s.converged {
        o.push_str("<p class=\"bad\">NOT CONVERGED: this is the last beat run, not a periodic steady state.</p>\n");
    }

    o.push_str("<h2 id=\"identity\">Network and run</h2>\n<table id=\"identity-table\">\n");
    row(&mut o, &[("network", false), (name.as_str(), false)]);
    row(&mut o, &[("description", false), (r.network_input.path.as_str(), false)]);
    row(&mut o, &[("SHA-256 of the description's text", false), (r.network_input.sha256.as_str(), false)]);
    row(&mut o, &[("command", false), (r.command, false)]);
    row(&mut o, &[("sphygmo version", false), (env!("CARGO_PKG_VERSION"), false)]);
    o.push_str("</table>\n");

    o.push_str("<h2 id=\"summary\">Summary</h2>\n<table id=\"summary-table\">\n");
    o.push_str("<tr><th>quantity</th><th>value</th><th>unit</th></tr>\n");
    let mut quantity = |what: &str, v: Option<f64>, decimals: usize, unit: &str| {
        if let Some(v) = v {
            row(&mut o, &[(what, false), (&number(v, decimals), true), (unit, false)]);
        }
    };
    quantity("heart rate", Some(s.heart_rate_bpm), 1, "bpm");
    quantity("cardiac output", Some(s.cardiac_output_l_min), 2, "L/min");
    quantity("stroke volume", Some(s.stroke_volume_ml), 1, "ml");
    quantity("ejection fraction", s.ejection_fraction, 3, "");
    quantity("LV end-diastolic volume", s.lv_edv_ml, 1, "ml");
    quantity("LV end-systolic volume", s.lv_esv_ml, 1, "ml");
    quantity("LV peak pressure", s.lv_peak_pressure_mmhg, 1, "mmHg");
    quantity("mean venous pressure", s.mean_venous_pressure_mmhg, 1, "mmHg");
    quantity("blood volume drift over the run", Some(s.volume_drift_ml), 4, "ml");
    quantity("beats run", Some(s.beats as f64), 0, "");
    quantity("last beat-to-beat change", Some(100.0 * s.last_beat_change), 3, "% of pulse pressure");
    quantity("nodes", Some(s.nodes as f64), 0, "");
    quantity("time steps", Some(s.steps as f64), 0, "");
    quantity("wall-clock time", Some(s.wall_seconds), 2, "s");
    row(&mut o, &[("driven by", false), (s.driven_by, false), ("", false)]);
    row(&mut o, &[("converged", false), (if s.converged { "yes" } else { "no" }, false), ("", false)]);
    o.push_str(
        "</table>\n<h3>Sites</h3>\n<table id=\"sites-table\">\n<tr><th>site</th><th>systolic (mmHg)</th>\
                <th>diastolic (mmHg)</th><th>mean (mmHg)</th><th>pulse pressure (mmHg)</th><th>mean flow (ml/s)</th>\
                </tr>\n",
    );
    for (site, v) in &s.sites {
        let cells = [
            number(v.systolic_mmhg, 1),
            number(v.diastolic_mmhg, 1),
            number(v.mean_mmhg, 1),
            number(v.pulse_pressure_mmhg, 1),
            number(v.mean_flow_ml_s, 2),
        ];
        let mut all = vec![(site.as_str(), false)];
        all.extend(cells.iter().map(|c| (c.as_str(), true)));
        row(&mut o, &all);
    }
    o.push_str("</table>\n");
    if !r.notes.is_empty() {
        o.push_str("<ul id=\"notes\">\n");
        for n in r.notes {
            let _ = writeln!(o, "<li>{}</li>", escape(n));
        }
        o.push_str("</ul>\n");
    }

    o.push_str("<h2 id=\"plots\">Plots</h2>\n");
    for (caption, [png, svg]) in r.plots {
        let text = std::fs::read_to_string(svg).map_err(|e| anyhow!("cannot read {}: {e}", svg.display()))?;
        let element = svg_element(&text).map_err(|e| anyhow!("{}: {e}", svg.display()))?;
        let file = |p: &PathBuf| p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let _ = write!(
            o,
            "<figure>\n{element}\n<figcaption>{} ({} and {} beside this page)</figcaption>\n</figure>\n",
            escape(caption),
            escape(&file(png)),
            escape(&file(svg))
        );
    }

    o.push_str("<h2 id=\"parameters\">Parameters</h2>\n<table id=\"parameters-table\">\n");
    o.push_str("<tr><th>name</th><th>value</th><th>unit</th><th>meaning</th></tr>\n");
    for (pname, value) in &s.parameters {
        let spec = PARAMETERS.iter().find(|p| p.name == *pname);
        let value = format!("{value:.6}");
        let value = value.trim_end_matches('0').trim_end_matches('.');
        row(
            &mut o,
            &[
                (*pname, false),
                (value, true),
                (spec.map_or("", |p| p.unit), false),
                (spec.map_or("", |p| p.meaning), false),
            ],
        );
    }
    o.push_str("</table>\n<h3>Model settings</h3>\n<table id=\"settings-table\">\n");
    for (k, v) in r.settings {
        row(&mut o, &[(k.as_str(), false), (v.as_str(), false)]);
    }
    o.push_str("</table>\n</body>\n</html>\n");
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping_leaves_no_markup() {
        let e = escape("<script>alert('x & \"y\"')</script>");
        assert_eq!(e, "&lt;script&gt;alert(&#39;x &amp; &quot;y&quot;&#39;)&lt;/script&gt;");
        assert!(!e.contains(['<', '>', '"', '\'']));
    }

    #[test]
    fn the_svg_element_is_cut_out_of_its_document() {
        let doc = "<?xml version=\"1.0\"?>\n<svg width=\"1\" height=\"1\"><text>a</text></svg>\n";
        assert_eq!(svg_element(doc).unwrap(), "<svg width=\"1\" height=\"1\"><text>a</text></svg>");
        assert!(svg_element("<html></html>").is_err());
    }
}
