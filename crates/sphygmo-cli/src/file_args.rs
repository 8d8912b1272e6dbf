//! The file and folder arguments, spelled the same way in every command: `--network FILE` (a network description,
//! TOML), `--library DIR` (a library folder), `--waveform FILE` (a waveform CSV). Where a command took the file as
//! a positional argument before (`network check FILE`, `library show DIR`, `analyze … FILE`), the positional form
//! is kept as an alias: exactly one of the two must be given (clap refuses both, or neither).

use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// A required path given as `--FLAG VALUE` or, as before, positionally.
macro_rules! path_arg {
    ($(#[$meta:meta])* $name:ident, $flag:ident, $positional:ident, $value:tt, $help:tt) => {
        $(#[$meta])*
        #[derive(clap::Args)]
        #[group(required = true, multiple = false)]
        pub struct $name {
            #[doc = $help]
            #[arg(long, value_name = $value)]
            $flag: Option<PathBuf>,
            /// The same, as a positional argument (the older spelling, kept as an alias).
            #[arg(value_name = $value)]
            $positional: Option<PathBuf>,
        }

        impl $name {
            /// The path given, by either spelling.
            pub fn path(&self) -> Result<&Path> {
                match (&self.$flag, &self.$positional) {
                    (Some(p), None) | (None, Some(p)) => Ok(p.as_path()),
                    _ => bail!(concat!(
                        "give --",
                        stringify!($flag),
                        " ",
                        $value,
                        " once (or the positional ",
                        $value,
                        ")"
                    )),
                }
            }
        }
    };
}

path_arg!(
    /// `--network FILE` (or positional FILE), required: `network check`.
    NetworkFileArg,
    network,
    network_file,
    "FILE",
    "The network description (TOML)."
);

path_arg!(
    /// `--library DIR` (or positional DIR), required: `library show`.
    LibraryDirArg,
    library,
    library_dir,
    "DIR",
    "The library directory (`sphygmo library build`)."
);

path_arg!(
    /// `--waveform FILE` (or positional FILE), required: the `analyze` commands.
    WaveformArg,
    waveform,
    waveform_file,
    "FILE",
    "Waveform CSV: a time column (s) and the columns to analyse; lines starting with # are comments."
);
