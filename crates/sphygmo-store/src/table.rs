//! `DIR/library.parquet`: the library's runs as one columnar table, for pandas, polars or pyarrow without sphygmo.
//!
//! **Rows**: one per run and site, in grid order and the header's site order. A run that failed (diverged, or its
//! point could not be mapped to the model) is one row with `site`, the features, `sample_interval_s` and
//! `pressure_mmhg` null and `failure` its reason, so that the table lists every point that was run. A run that did
//! not reach the steady state within the beat limit keeps its rows (its last beat and that beat's features) with
//! `converged` false: filter on `converged` for what the surrogates use. Points not run yet have no rows.
//!
//! **Columns** (units in the names, as `sphygmo space --out` writes them): `point` (grid index, int64); the six
//! parameters `hr_bpm`, `elv_max_dyn_cm5` and `elv_max_mmhg_ml` (the same contractility in both units),
//! `edv_ml`, `omega_percent`, `cvp_mmhg`, `svr_pru` (float64); `converged` (bool); `site` (string); every feature
//! of [`Feature::ALL`] by its name with its unit (`mean_mmhg`, `systolic_mmhg`, `diastolic_mmhg`,
//! `pulse_pressure_mmhg`, `max_dpdt_mmhg_s`, `time_to_peak_s`, `period_s`, `time_to_notch_s`; float64, null where
//! not read: no notch, or `features_error` says why); `features_error` (string); `failure` (string);
//! `sample_interval_s` (float64); `pressure_mmhg` (list of float64: the steady beat from the start of systole).
//!
//! **Key-value metadata** (in the file's metadata and in the Arrow schema's, so `pyarrow.parquet.read_table(..)
//! .schema.metadata` has them): `sphygmo_library_header`, the header ([`LibraryHeader`], compact JSON;
//! `library.json` stays the folder's header), and `sphygmo_library_runs`, a fingerprint of the run files the table
//! was made from, by which [`crate::table_status`] tells whether the table is current. One row group, uncompressed
//! (no codec is built in, to keep the build small).

use crate::StoreError;
use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder, ListBuilder, StringBuilder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::schema::types::ColumnPath;
use sphygmo::estimate::inversion::Feature;
use sphygmo::estimate::library::{fnv1a64, Library, LibraryHeader, RunOutcome};
use sphygmo::units::cgs_to_mmhg_per_ml;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// The table's file name in a library folder.
pub const TABLE_FILE: &str = "library.parquet";
/// The key of the header's JSON in the file's key-value metadata.
pub const HEADER_KEY: &str = "sphygmo_library_header";
/// The key of the run files' fingerprint in the file's key-value metadata.
pub const RUNS_KEY: &str = "sphygmo_library_runs";

/// The fingerprint of a folder's run files, `(grid index, bytes)` in grid order: FNV-1a 64 of each index, length
/// and content in turn.
pub fn runs_fingerprint<'a>(files: impl IntoIterator<Item = (usize, &'a [u8])>) -> String {
    let mut all = Vec::new();
    for (index, bytes) in files {
        all.extend_from_slice(format!("{index}:{}:", bytes.len()).as_bytes());
        all.extend_from_slice(bytes);
    }
    format!("fnv1a64:{:016x}", fnv1a64(&all))
}

/// The library's runs as one record batch (see the module's notes), with `metadata` as its schema's metadata.
pub fn record_batch(
    library: &Library,
    metadata: HashMap<String, String>,
) -> Result<RecordBatch, arrow_schema::ArrowError> {
    let mut point = Int64Builder::new();
    let mut params: Vec<Float64Builder> = (0..7).map(|_| Float64Builder::new()).collect();
    let mut converged = BooleanBuilder::new();
    let mut site = StringBuilder::new();
    let mut features: Vec<Float64Builder> = Feature::ALL.iter().map(|_| Float64Builder::new()).collect();
    let mut features_error = StringBuilder::new();
    let mut failure = StringBuilder::new();
    let mut sample_interval = Float64Builder::new();
    let mut pressure = ListBuilder::new(Float64Builder::new());
    for run in &library.runs {
        let p = &run.point;
        let values = [
            p.hr_bpm,
            p.elv_max_dyn_cm5,
            cgs_to_mmhg_per_ml(p.elv_max_dyn_cm5),
            p.edv_ml,
            100.0 * p.omega,
            p.cvp_mmhg,
            p.svr_pru,
        ];
        let mut row = |site_name: Option<&str>, converged_flag: bool| {
            point.append_value(run.index as i64);
            for (b, v) in params.iter_mut().zip(values) {
                b.append_value(v);
            }
            converged.append_value(converged_flag);
            site.append_option(site_name);
        };
        match &run.outcome {
            RunOutcome::Failed { reason } => {
                row(None, false);
                for b in &mut features {
                    b.append_null();
                }
                features_error.append_null();
                failure.append_value(reason);
                sample_interval.append_null();
                pressure.append_null();
            }
            RunOutcome::Ran { converged: c, sample_interval_s, sites, .. } => {
                for s in sites {
                    row(Some(&s.site), *c);
                    match &s.features {
                        Ok(f) => {
                            for (b, feature) in features.iter_mut().zip(Feature::ALL) {
                                b.append_option(feature.value(f));
                            }
                            features_error.append_null();
                        }
                        Err(e) => {
                            for b in &mut features {
                                b.append_null();
                            }
                            features_error.append_value(e);
                        }
                    }
                    failure.append_null();
                    sample_interval.append_value(*sample_interval_s);
                    pressure.values().append_slice(&s.pressure_mmhg);
                    pressure.append(true);
                }
            }
        }
    }
    let mut columns: Vec<(&str, ArrayRef, bool)> = vec![("point", Arc::new(point.finish()) as ArrayRef, false)];
    for (name, mut b) in PARAMETER_COLUMNS.into_iter().zip(params) {
        columns.push((name, Arc::new(b.finish()), false));
    }
    columns.push(("converged", Arc::new(converged.finish()), false));
    columns.push(("site", Arc::new(site.finish()), true));
    for (feature, mut b) in Feature::ALL.into_iter().zip(features) {
        columns.push((feature.name(), Arc::new(b.finish()), true));
    }
    columns.push(("features_error", Arc::new(features_error.finish()), true));
    columns.push(("failure", Arc::new(failure.finish()), true));
    columns.push(("sample_interval_s", Arc::new(sample_interval.finish()), true));
    columns.push(("pressure_mmhg", Arc::new(pressure.finish()), true));
    let schema = Schema::new(
        columns
            .iter()
            .map(|(name, a, nullable)| Field::new(*name, a.data_type().clone(), *nullable))
            .collect::<Vec<_>>(),
    )
    .with_metadata(metadata);
    RecordBatch::try_new(Arc::new(schema), columns.into_iter().map(|(_, a, _)| a).collect())
}

/// The parameter columns, in order: the six parameters of [`sphygmo::estimate::Axis::ALL`], E_lv,max in both units.
pub const PARAMETER_COLUMNS: [&str; 7] =
    ["hr_bpm", "elv_max_dyn_cm5", "elv_max_mmhg_ml", "edv_ml", "omega_percent", "cvp_mmhg", "svr_pru"];

/// Write `library`'s table to `path` atomically (a temporary sibling, then a rename), with the header and the run
/// files' `fingerprint` in its metadata.
pub(crate) fn write_table(path: &Path, library: &Library, fingerprint: &str) -> Result<(), StoreError> {
    let fail = |reason: String| StoreError::Table { path: path.to_path_buf(), reason };
    let header = serde_json::to_string(&library.header).map_err(|e| fail(e.to_string()))?;
    let keys = [(HEADER_KEY.to_string(), header), (RUNS_KEY.to_string(), fingerprint.to_string())];
    // In the Arrow schema too, where pyarrow's `table.schema.metadata` and polars look.
    let batch = record_batch(library, keys.iter().cloned().collect()).map_err(|e| fail(e.to_string()))?;
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(keys.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect()))
        // The beats' samples are nearly all distinct: a dictionary only adds to them.
        .set_column_dictionary_enabled(
            ColumnPath::from(vec!["pressure_mmhg".into(), "list".into(), "item".into()]),
            false,
        )
        .build();
    let temp = crate::atomic::temp_sibling(path);
    let written = (|| -> Result<(), StoreError> {
        let file = std::fs::File::create(&temp).map_err(|source| StoreError::Io {
            action: "write",
            path: path.to_path_buf(),
            source,
        })?;
        let mut writer = ArrowWriter::try_new(file, batch.schema(), Some(props)).map_err(|e| fail(e.to_string()))?;
        writer.write(&batch).map_err(|e| fail(e.to_string()))?;
        writer.close().map_err(|e| fail(e.to_string()))?;
        Ok(())
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&temp);
        return Err(e);
    }
    crate::atomic::commit(&temp, path)
}

/// The header JSON and the run fingerprint recorded in a table's metadata (either may be absent).
pub(crate) fn read_table_keys(path: &Path) -> Result<(Option<String>, Option<String>), String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let reader = SerializedFileReader::new(file).map_err(|e| e.to_string())?;
    let kv = reader.metadata().file_metadata().key_value_metadata();
    let get = |key: &str| kv.and_then(|kv| kv.iter().find(|k| k.key == key)).and_then(|k| k.value.clone());
    Ok((get(HEADER_KEY), get(RUNS_KEY)))
}

/// Whether `header` is the one a table's metadata records.
pub(crate) fn same_header(recorded: &str, header: &LibraryHeader) -> bool {
    serde_json::from_str::<LibraryHeader>(recorded).is_ok_and(|h| h == *header)
}
