//! `sphygmo bench`'s argument errors, which fail before any timed run (the timed sections themselves are measured
//! in release builds, never in tests).

mod common;
use common::*;

#[test]
fn bench_refuses_missing_data_and_unknown_sections_at_once() {
    let out = sphygmo(&["bench", "--sections", "adan56", "--data", "/nonexistent", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let e = stderr(&out);
    assert!(e.contains("/nonexistent/boileau2015_adan56/openbf_adan56.yaml") && e.contains("--data"), "{e}");
    assert!(stdout(&out).is_empty());
    let out = sphygmo(&["bench", "--sections", "standard,bogus"]);
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(e.contains("bogus") && ["standard", "library", "adan56", "memory"].iter().all(|s| e.contains(s)), "{e}");
}
