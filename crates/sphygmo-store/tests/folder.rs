//! The library folder without running the model: runs made up (a beat, features, a failure), written, read back,
//! sharded, merged and tabulated. The CLI's tests run real builds (`crates/sphygmo-cli/tests/library_cli.rs`).

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type};
use arrow_array::Array;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use sphygmo::analysis::features::{FeatureOptions, Features};
use sphygmo::estimate::inversion::Feature;
use sphygmo::estimate::library::{
    LibraryFriction, LibraryHeader, LibraryMemory, LibraryPhysics, LibraryPoint, LibraryRun, LibraryWall, RunOutcome,
    SiteBeat,
};
use sphygmo::estimate::{ParameterSpace, ScreeningCriteria};
use sphygmo::network::standard_case;
use sphygmo_store::{merge_with_warnings, open, run_path, table_status, LibraryDir, Shard, StoreError, TableStatus};
use std::fs;
use std::path::{Path, PathBuf};

fn header(n: usize) -> LibraryHeader {
    let space = ParameterSpace::thesis();
    let grid = space.grid(4).unwrap();
    let points = (0..n).map(|k| LibraryPoint { index: 3 * k + 1, point: grid.point(3 * k + 1) }).collect();
    let physics = LibraryPhysics {
        friction: LibraryFriction::Poiseuille,
        wall: LibraryWall::Elastic,
        memory: LibraryMemory::Recursive,
        cfl: 0.9,
        steady_tolerance: 0.02,
        max_beats: 40,
        sample_interval_s: 1e-3,
    };
    LibraryHeader::new(
        &standard_case(),
        physics,
        &space,
        4,
        ScreeningCriteria::default(),
        &FeatureOptions::default(),
        points,
    )
}

/// A made-up run of point `p`: failed for every fifth point, not converged for every seventh, else two sites with
/// a beat of `7 + k` samples, one of them without a notch and one site's features unreadable at odd points.
fn run(h: &LibraryHeader, p: LibraryPoint) -> LibraryRun {
    let k = p.index as f64;
    let outcome = if p.index.is_multiple_of(5) {
        RunOutcome::Failed { reason: format!("diverged at point {}", p.index) }
    } else {
        let site = |name: &str, shift: f64, notch: Option<f64>| SiteBeat {
            site: name.into(),
            pressure_mmhg: (0..7 + p.index % 4).map(|j| 80.0 + shift + j as f64 * 1.25).collect(),
            velocity_cm_s: None,
            features: Ok(Features {
                mean: 90.0 + k,
                systolic: 120.0 + shift,
                diastolic: 70.0 - shift,
                pulse_pressure: 50.0 + 2.0 * shift,
                max_dpdt: 900.0 + k,
                time_to_peak_s: 0.125,
                period_s: 0.8,
                time_to_notch_s: notch,
                inflection_time_s: notch.map(|t| 0.5 * t),
                augmentation_index: None,
            }),
        };
        let mut radial = site("radial", 3.0, None);
        if p.index % 2 == 1 {
            radial.features = Err("no upstroke".into());
        }
        RunOutcome::Ran {
            converged: !p.index.is_multiple_of(7),
            beats: 9,
            last_change: 1e-3,
            period_s: 0.8,
            sample_interval_s: 1e-3,
            sites: vec![site("aortic root", 0.0, Some(0.3 + k * 1e-3)), radial],
        }
    };
    LibraryRun { index: p.index, point: p.point, outcome, wall_s: 0.25, library: Some(h.identity()) }
}

/// Build `dir` (as shard `shard`), running every point it is given.
fn build(dir: &Path, h: &LibraryHeader, shard: Option<Shard>) -> sphygmo::estimate::library::Library {
    let (open, todo, warnings) = LibraryDir::begin(dir, h, shard).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    std::thread::scope(|s| {
        for chunk in todo.chunks(3) {
            let open = &open;
            s.spawn(move || {
                for p in chunk {
                    open.write_run(&run(h, *p)).unwrap();
                }
            });
        }
    });
    open.finish().unwrap()
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<_> = fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), fs::read(&p).unwrap()))
        .collect();
    out.sort();
    out
}

#[test]
fn a_build_writes_its_runs_and_a_table_whose_values_are_the_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("lib");
    let h = header(12);
    let library = build(&dir, &h, None);
    assert_eq!(library.runs.len(), 12);
    assert_eq!(library.runs, h.points.iter().map(|p| run(&h, *p)).collect::<Vec<_>>());
    assert!(!dir.join(".lock").exists());
    assert_eq!(table_status(&dir).unwrap(), TableStatus::Current);
    let (back, warnings) = open(&dir).unwrap();
    assert!(warnings.is_empty());
    assert_eq!(back, library);

    // The table, read with the parquet crate's Arrow reader.
    let file = fs::File::open(dir.join("library.parquet")).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let kv = builder.metadata().file_metadata().key_value_metadata().unwrap().clone();
    let recorded = kv.iter().find(|k| k.key == "sphygmo_library_header").unwrap().value.clone().unwrap();
    assert_eq!(serde_json::from_str::<LibraryHeader>(&recorded).unwrap(), h);
    let in_schema = builder.schema().metadata().get("sphygmo_library_header").cloned();
    assert_eq!(in_schema.as_ref(), Some(&recorded), "the header in the Arrow schema's metadata too");
    let batches: Vec<_> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let batch = arrow_select_concat(&batches);
    let failed = h.points.iter().filter(|p| p.index.is_multiple_of(5)).count();
    assert_eq!(batch.num_rows(), failed + 2 * (12 - failed));
    let col = |name: &str| batch.column_by_name(name).unwrap_or_else(|| panic!("no column {name}")).clone();
    let point = col("point");
    let point = point.as_primitive::<Int64Type>();
    let site = col("site");
    let site = site.as_string::<i32>();
    let failure = col("failure");
    let failure = failure.as_string::<i32>();
    let converged = col("converged");
    let converged = converged.as_boolean();
    let pressure = col("pressure_mmhg");
    let pressure = pressure.as_list::<i32>();
    let mut row = 0;
    for r in &library.runs {
        let f64_at = |name: &str, row: usize| col(name).as_primitive::<Float64Type>().value(row);
        match &r.outcome {
            RunOutcome::Failed { reason } => {
                assert_eq!(point.value(row), r.index as i64);
                assert!(site.is_null(row) && pressure.is_null(row) && !converged.value(row));
                assert_eq!(failure.value(row), reason);
                assert!(col("mean_mmhg").is_null(row) && col("sample_interval_s").is_null(row));
                row += 1;
            }
            RunOutcome::Ran { converged: c, sites, sample_interval_s, .. } => {
                for s in sites {
                    assert_eq!(point.value(row), r.index as i64);
                    assert_eq!(f64_at("hr_bpm", row), r.point.hr_bpm);
                    assert_eq!(f64_at("elv_max_dyn_cm5", row), r.point.elv_max_dyn_cm5);
                    assert_eq!(f64_at("elv_max_mmhg_ml", row), r.point.elv_max_dyn_cm5 / 1333.22);
                    assert_eq!(f64_at("edv_ml", row), r.point.edv_ml);
                    assert_eq!(f64_at("omega_percent", row), 100.0 * r.point.omega);
                    assert_eq!(f64_at("cvp_mmhg", row), r.point.cvp_mmhg);
                    assert_eq!(f64_at("svr_pru", row), r.point.svr_pru);
                    assert_eq!(converged.value(row), *c);
                    assert_eq!(site.value(row), s.site);
                    assert!(failure.is_null(row));
                    assert_eq!(f64_at("sample_interval_s", row), *sample_interval_s);
                    let beat = pressure.value(row);
                    assert_eq!(beat.as_primitive::<Float64Type>().values().to_vec(), s.pressure_mmhg);
                    match &s.features {
                        Ok(f) => {
                            for feature in Feature::ALL {
                                let c = col(feature.name());
                                match feature.value(f) {
                                    Some(v) => assert_eq!(c.as_primitive::<Float64Type>().value(row), v),
                                    None => assert!(c.is_null(row), "{}", feature.name()),
                                }
                            }
                            assert!(col("features_error").is_null(row));
                        }
                        Err(e) => {
                            assert!(col("mean_mmhg").is_null(row));
                            assert_eq!(col("features_error").as_string::<i32>().value(row), e);
                        }
                    }
                    row += 1;
                }
            }
        }
    }
    assert_eq!(row, batch.num_rows());

    // A run file changed after the table was made: the table is stale; a resumed build makes it current again.
    let first = run_path(&dir, h.points[1].index);
    let mut v: serde_json::Value = serde_json::from_slice(&fs::read(&first).unwrap()).unwrap();
    v["wall_s"] = 9.0.into();
    fs::write(&first, serde_json::to_vec(&v).unwrap()).unwrap();
    assert_eq!(table_status(&dir).unwrap(), TableStatus::Stale);
    let (open_dir, todo, _) = LibraryDir::begin(&dir, &h, None).unwrap();
    assert!(todo.is_empty());
    open_dir.finish().unwrap();
    assert_eq!(table_status(&dir).unwrap(), TableStatus::Current);
    fs::write(dir.join("library.parquet"), b"not parquet").unwrap();
    assert!(matches!(table_status(&dir).unwrap(), TableStatus::Unreadable(_)));
}

fn arrow_select_concat(batches: &[arrow_array::RecordBatch]) -> arrow_array::RecordBatch {
    assert_eq!(batches.len(), 1, "one row group, one batch");
    batches[0].clone()
}

#[test]
fn four_shards_merged_are_the_unsharded_library_file_by_file() {
    let tmp = tempfile::tempdir().unwrap();
    let h = header(11);
    let whole = tmp.path().join("whole");
    build(&whole, &h, None);
    let shards: Vec<PathBuf> = (1..=4).map(|k| tmp.path().join(format!("shard-{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let shard = Shard::new(k + 1, 4).unwrap();
        let lib = build(dir, &h, Some(shard));
        // Strided: positions k, k+4, k+8.
        let expected: Vec<usize> = h.points.iter().skip(k).step_by(4).map(|p| p.index).collect();
        assert_eq!(lib.runs.iter().map(|r| r.index).collect::<Vec<_>>(), expected);
        assert_eq!(lib.header.shard, Some(shard));
        let (_, warnings) = open(dir).unwrap();
        assert!(warnings[0].contains(&format!("shard {shard} of a library ({} of its 11 points)", expected.len())));
        // Resuming a shard folder as another shard, or as the whole library, is refused.
        let other = Shard::new((k + 1) % 4 + 1, 4).unwrap();
        let e = LibraryDir::begin(dir, &h, Some(other)).unwrap_err();
        assert!(matches!(e, StoreError::Incompatible { .. }), "{e}");
        assert!(LibraryDir::begin(dir, &h, None).is_err());
    }
    let merged = tmp.path().join("merged");
    let (lib, warnings) = merge_with_warnings(&merged, &shards).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(lib.header, h);
    assert_eq!(files(&merged), files(&whole), "the run files, byte for byte");
    assert_eq!(fs::read(merged.join("library.json")).unwrap(), fs::read(whole.join("library.json")).unwrap());
    assert_eq!(
        fs::read(merged.join("library.parquet")).unwrap(),
        fs::read(whole.join("library.parquet")).unwrap(),
        "the same table"
    );
    assert_eq!(table_status(&merged).unwrap(), TableStatus::Current);
    let left: Vec<_> = fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");

    // Into a folder that is not empty: refused. The same shard twice: refused, naming the point and both folders.
    let e = merge_with_warnings(&merged, &shards).unwrap_err();
    assert!(matches!(e, StoreError::MergeTarget { .. }), "{e}");
    let again = tmp.path().join("again");
    let e = merge_with_warnings(&again, &[shards[0].clone(), shards[1].clone(), shards[0].clone()]).unwrap_err();
    assert!(matches!(e, StoreError::MergeDuplicate { .. }) && e.to_string().contains("shard-1"), "{e}");
    let copy = tmp.path().join("shard-1-again");
    build(&copy, &h, Some(Shard::new(1, 4).unwrap()));
    let e = merge_with_warnings(&again, &[shards[0].clone(), shards[1].clone(), copy]).unwrap_err();
    assert!(matches!(e, StoreError::MergeOverlap { index: 1, .. }), "{e}");
    assert!(e.to_string().contains("shard-1 and") && e.to_string().contains("shard-1-again"), "{e}");
    let e = merge_with_warnings(&again, &[shards[1].clone(), whole.clone()]).unwrap_err();
    assert!(matches!(e, StoreError::MergeOverlap { .. }), "{e}");
    assert!(!again.exists(), "a failed merge leaves nothing");

    // A shard missing: the rest merged, the missing points named; a build into the result runs them.
    let (lib, warnings) = merge_with_warnings(&again, &shards[..3]).unwrap();
    let missing: Vec<usize> = h.points.iter().skip(3).step_by(4).map(|p| p.index).collect();
    assert_eq!(lib.missing(), missing);
    assert!(warnings.iter().any(|w| w.contains("belong to no folder given")), "{warnings:?}");
    assert!(warnings.iter().any(|w| w.contains(&format!("{} of the library's 11 points have no run", missing.len()))));
    let (_, todo, _) = LibraryDir::begin(&again, &h, None).unwrap();
    assert_eq!(todo.iter().map(|p| p.index).collect::<Vec<_>>(), missing);
}

#[test]
fn a_merge_refuses_another_librarys_shard_and_a_shard_being_built() {
    let tmp = tempfile::tempdir().unwrap();
    let h = header(6);
    let a = tmp.path().join("a");
    build(&a, &h, Some(Shard::new(1, 2).unwrap()));
    let other = LibraryHeader { physics: LibraryPhysics { cfl: 0.5, ..h.physics }, ..h.clone() };
    let b = tmp.path().join("b");
    build(&b, &other, Some(Shard::new(2, 2).unwrap()));
    let out = tmp.path().join("out");
    let e = merge_with_warnings(&out, &[a.clone(), b.clone()]).unwrap_err();
    assert!(matches!(e, StoreError::MergeMismatch { .. }), "{e}");
    let source = std::error::Error::source(&e).unwrap().to_string();
    assert!(source.contains("different physics"), "{source}");
    assert!(!out.exists());

    let c = tmp.path().join("c");
    let (building, _, _) = LibraryDir::begin(&c, &h, Some(Shard::new(2, 2).unwrap())).unwrap();
    let e = merge_with_warnings(&out, &[a.clone(), c.clone()]).unwrap_err();
    assert!(matches!(e, StoreError::Locked { .. }), "{e}");
    drop(building);
    assert!(merge_with_warnings(&out, &[a, c]).is_ok());
    assert!(matches!(merge_with_warnings(&tmp.path().join("x"), &[]), Err(StoreError::NothingToMerge)));
    let e = merge_with_warnings(&tmp.path().join("y"), &[tmp.path().join("nothing")]).unwrap_err();
    assert!(matches!(e, StoreError::NotALibrary { .. }), "{e}");
    assert!(!tmp.path().join("nothing").exists(), "no lock file made in a folder that is not a library");
}

#[test]
fn a_run_of_another_folder_is_refused_and_bad_run_files_are_set_aside_with_a_warning() {
    let tmp = tempfile::tempdir().unwrap();
    let h = header(4);
    let dir = tmp.path().join("lib");
    let (open_dir, todo, _) = LibraryDir::begin(&dir, &h, Some(Shard::new(1, 2).unwrap())).unwrap();
    assert_eq!(todo.len(), 2);
    let e = open_dir.write_run(&run(&h, h.points[1])).unwrap_err();
    assert!(matches!(e, StoreError::ForeignRun { index, .. } if index == h.points[1].index), "{e}");
    open_dir.write_run(&run(&h, h.points[0])).unwrap();
    open_dir.write_run(&run(&h, h.points[2])).unwrap();
    drop(open_dir);
    fs::write(run_path(&dir, h.points[2].index), b"{\"index\":").unwrap();
    let (lib, warnings) = open(&dir).unwrap();
    assert_eq!(lib.runs.len(), 1);
    assert!(warnings.iter().any(|w| w.contains("point-0007.json is not a whole run")), "{warnings:?}");
    let (_, todo, warnings) = LibraryDir::begin(&dir, &h, Some(Shard::new(1, 2).unwrap())).unwrap();
    assert_eq!(todo, vec![h.points[2]]);
    assert!(warnings[0].contains("set aside, to be run again"), "{warnings:?}");
}
