//! `sphygmo simulate --report`: the self-contained report.html, checked as text and opened in headless Chromium
//! (skipped, saying so, when no Chromium is installed; `.ci/run` installs it).

mod common;
use common::*;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The Y bifurcation with a network name and a segment name that are markup, to see them escaped.
fn hostile_network(dir: &Path) -> PathBuf {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/networks/y-bifurcation.toml");
    let text = std::fs::read_to_string(fixture).unwrap();
    let text = text.replacen("name = \"Y bifurcation\"", "name = \"Y <script>alert('x')</script> & co\"", 1).replacen(
        "name = \"left branch\"",
        "name = \"left <b>branch</b>\"",
        1,
    );
    let path = dir.join("hostile.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// A Chromium on the PATH, if there is one.
fn chromium() -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
        .find(|p| p.is_file())
}

/// The DOM Chromium builds from `page` and the page's console messages (Chromium's `CONSOLE` log lines).
fn open_headless(browser: &Path, page: &Path, profile: &Path) -> (String, Vec<String>) {
    let url = format!("file://{}", page.canonicalize().unwrap().display());
    let mut child = Command::new(browser)
        .args(["--headless", "--disable-gpu", "--no-sandbox", "--enable-logging=stderr", "--v=0", "--dump-dom"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg(&url)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("chromium starts");
    // Read both pipes on threads so that neither fills up, and give up after a minute.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut out, &mut s).ok();
        s
    });
    let err = std::thread::spawn(move || {
        let mut s = String::new();
        std::io::Read::read_to_string(&mut err, &mut s).ok();
        s
    });
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(90) {
            child.kill().ok();
            panic!("chromium did not finish with {url} in 90 s");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let console = err.join().unwrap().lines().filter(|l| l.contains(":CONSOLE")).map(str::to_string).collect();
    (out.join().unwrap(), console)
}

#[test]
fn the_report_is_one_self_contained_escaped_page_that_a_browser_renders_without_errors() {
    let dir = temp_dir("report");
    let net = hostile_network(&dir);
    let out_dir = dir.join("run");
    let out =
        sphygmo(&["simulate", "--network", net.to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "--report"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let page = out_dir.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();

    // Escaped: the names appear as text, never as markup.
    assert!(html.contains("Y &lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; co"), "the network name");
    assert!(!html.contains("<script") && !html.contains("<b>"), "unescaped markup in the report");
    // Self-contained: nothing to fetch (the SVG namespace is a name, not a request).
    for fetch in ["<link", "src=", "url(", "@import", "href=\"http"] {
        assert!(!html.contains(fetch), "the report refers to something outside it: {fetch}");
    }
    // The table, the plots inline, the parameters, and the network's identity: the hash the manifest records.
    assert!(html.contains("id=\"summary-table\"") && html.contains("id=\"parameters-table\""));
    assert!(html.contains("cardiac output") && html.contains("L/min") && html.contains("mmHg"));
    let svgs = html.matches("<svg").count();
    assert!(svgs >= 5, "{svgs} inline plots");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("manifest.json")).unwrap()).unwrap();
    let hash = manifest.to_string();
    let sha = hash.split("\"sha256\":\"").nth(1).map(|s| &s[..64]).unwrap();
    assert!(html.contains(sha), "the report lacks the description's SHA-256 {sha}");
    // The plots are files beside it too, and the report is in the manifest like them.
    for f in ["sites.svg", "sites.png", "convergence.svg", "left_ventricle.png"] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    assert!(manifest.to_string().contains("report.html"));

    let Some(browser) = chromium() else {
        println!("SKIPPED the browser check: no chromium on the PATH (install the Debian package `chromium`)");
        return;
    };
    let profile = dir.join("profile");
    // First show that console errors are caught: a page that makes two.
    let control = dir.join("control.html");
    std::fs::write(&control, "<!DOCTYPE html><p>x</p><script>console.error('deliberate'); missing();</script>")
        .unwrap();
    let (_, console) = open_headless(&browser, &control, &profile);
    assert!(console.len() >= 2, "the console capture saw {console:?}");

    let (dom, console) = open_headless(&browser, &page, &profile);
    assert!(console.is_empty(), "console messages: {console:?}");
    assert!(dom.contains("id=\"summary-table\"") && dom.contains("id=\"sites-table\""), "the DOM lacks the tables");
    assert_eq!(dom.matches("<svg").count(), svgs, "the browser's DOM has another number of SVGs");
    assert!(dom.contains("</svg>") && dom.contains("<polyline") || dom.contains("<path"), "no curves in the DOM");
    std::fs::remove_dir_all(dir).ok();
}
