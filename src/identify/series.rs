//! A record: one free decay's channels sampled at common times, each sample with its sigma. In and
//! out as CSV: a time column `t_s`, each channel's column (its name, e.g. `rung_26_rad`) and
//! optionally its sigma's, named `<channel>_sigma`. An empty cell or `nan` is a sample that was not
//! measured (a lost or refused frame); a channel without a sigma column gets its sigma from the fit's
//! residual ([`super::fit`]).

use std::io::{Read, Write};
use std::path::Path;

use crate::validate::InvalidValue;

/// One channel of a record.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Its name (the CSV column's).
    pub name: String,
    /// The samples (rad, or the instrument's unit); NaN where none was measured.
    pub values: Vec<f64>,
    /// Each sample's 1-sigma, the values' unit; None when the record gives none.
    pub sigma: Option<Vec<f64>>,
}

/// A record: sample times and channels.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Sample times (s), increasing.
    pub t_s: Vec<f64>,
    /// The channels, each as long as `t_s`.
    pub channels: Vec<Channel>,
}

/// Why a series cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum SeriesError {
    /// The file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: String,
        /// What failed.
        error: std::io::Error,
    },
    /// The file's content is not a series.
    #[error("{path}: {problem}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong, naming the column or line.
        problem: String,
    },
    /// A value outside what is allowed.
    #[error(transparent)]
    Invalid(#[from] InvalidValue),
}

impl SeriesError {
    /// Every failure to read a series is the input's, but I/O on writing is the run's.
    pub fn kind(&self) -> crate::validate::ErrorKind {
        match self {
            Self::Io { .. } => crate::validate::ErrorKind::Run,
            _ => crate::validate::ErrorKind::UserInput,
        }
    }
}

impl Record {
    /// Read a record from a CSV file (module doc).
    pub fn read_csv(path: &Path) -> Result<Self, SeriesError> {
        let name = path.display().to_string();
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_string(&mut text))
            .map_err(|error| SeriesError::Io {
                path: name.clone(),
                error,
            })?;
        Self::parse_csv(&text).map_err(|problem| SeriesError::Format {
            path: name,
            problem,
        })
    }

    /// Parse CSV text (module doc); the error names the line or column.
    pub fn parse_csv(text: &str) -> Result<Self, String> {
        let mut lines = text
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
        let header: Vec<&str> = lines
            .next()
            .ok_or("empty: no header line")?
            .split(',')
            .map(str::trim)
            .collect();
        let t_col = header
            .iter()
            .position(|h| *h == "t_s")
            .ok_or("no `t_s` column (the sample times in seconds)")?;
        let value_cols: Vec<usize> = (0..header.len())
            .filter(|&i| i != t_col && !header[i].ends_with("_sigma"))
            .collect();
        for (i, h) in header.iter().enumerate() {
            if let Some(base) = h.strip_suffix("_sigma") {
                if !header.contains(&base) {
                    return Err(format!(
                        "column `{h}` is the sigma of `{base}`, which is missing"
                    ));
                }
            }
            if header[..i].contains(h) {
                return Err(format!("column `{h}` appears twice"));
            }
        }
        if value_cols.is_empty() {
            return Err("no channel column beside `t_s`".into());
        }
        let sigma_col = |base: &str| header.iter().position(|h| *h == format!("{base}_sigma"));
        let mut t_s = Vec::new();
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); value_cols.len()];
        let mut sigmas: Vec<Option<Vec<f64>>> = value_cols
            .iter()
            .map(|&c| sigma_col(header[c]).map(|_| Vec::new()))
            .collect();
        for (n, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != header.len() {
                return Err(format!(
                    "data line {}: {} cells, the header has {}",
                    n + 1,
                    cells.len(),
                    header.len()
                ));
            }
            let cell = |i: usize| -> Result<f64, String> {
                let c = cells[i];
                if c.is_empty() || c.eq_ignore_ascii_case("nan") {
                    return Ok(f64::NAN);
                }
                c.parse::<f64>().map_err(|_| {
                    format!(
                        "data line {}, column `{}`: {c:?} is not a number",
                        n + 1,
                        header[i]
                    )
                })
            };
            let t = cell(t_col)?;
            if !t.is_finite() || t_s.last().is_some_and(|&prev| t <= prev) {
                return Err(format!(
                    "data line {}: t_s = {t} (allowed: finite, increasing)",
                    n + 1
                ));
            }
            t_s.push(t);
            for (k, &c) in value_cols.iter().enumerate() {
                values[k].push(cell(c)?);
                if let Some(s) = &mut sigmas[k] {
                    let v = cell(sigma_col(header[c]).expect("exists"))?;
                    if v.is_finite() && v <= 0.0 {
                        return Err(format!(
                            "data line {}, column `{}_sigma`: {v} (allowed: > 0, or empty)",
                            n + 1,
                            header[c]
                        ));
                    }
                    s.push(v);
                }
            }
        }
        if t_s.len() < 3 {
            return Err(format!("{} samples (at least 3 needed)", t_s.len()));
        }
        Ok(Self {
            t_s,
            channels: value_cols
                .iter()
                .zip(values)
                .zip(sigmas)
                .map(|((&c, values), sigma)| Channel {
                    name: header[c].to_string(),
                    values,
                    sigma,
                })
                .collect(),
        })
    }

    /// Write the record as CSV (module doc); missing samples as empty cells.
    pub fn write_csv(&self, path: &Path) -> Result<(), SeriesError> {
        let io = |error| SeriesError::Io {
            path: path.display().to_string(),
            error,
        };
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        let mut header = vec!["t_s".to_string()];
        for c in &self.channels {
            header.push(c.name.clone());
            if c.sigma.is_some() {
                header.push(format!("{}_sigma", c.name));
            }
        }
        writeln!(out, "{}", header.join(",")).map_err(io)?;
        let num = |v: f64| {
            if v.is_finite() {
                format!("{v:e}")
            } else {
                String::new()
            }
        };
        for (i, t) in self.t_s.iter().enumerate() {
            let mut row = vec![format!("{t}")];
            for c in &self.channels {
                row.push(num(c.values[i]));
                if let Some(s) = &c.sigma {
                    row.push(num(s[i]));
                }
            }
            writeln!(out, "{}", row.join(",")).map_err(io)?;
        }
        out.flush().map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_csv_round_trips_with_missing_samples() {
        let text = "t_s,a_rad,a_rad_sigma,b\n0,1e-3,1e-4,2\n0.1,,1e-4,nan\n0.2,3e-3,,4\n";
        let r = Record::parse_csv(text).expect("parses");
        assert_eq!(r.t_s, vec![0.0, 0.1, 0.2]);
        assert_eq!(r.channels.len(), 2);
        assert!(r.channels[0].values[1].is_nan());
        assert!(r.channels[0].sigma.as_ref().expect("sigma")[2].is_nan());
        assert!(r.channels[1].sigma.is_none());
        let dir = std::env::temp_dir().join(format!("heliotwist-series-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("r.csv");
        r.write_csv(&path).expect("writes");
        let back = Record::read_csv(&path).expect("reads");
        assert_eq!(back.t_s, r.t_s);
        assert_eq!(back.channels[0].values[0], 1e-3);
        assert!(back.channels[0].values[1].is_nan());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn bad_series_name_what_is_wrong() {
        for (text, needle) in [
            ("x,a\n0,1\n", "t_s"),
            ("t_s,a\n0,1\n0,2\n0.2,3\n", "increasing"),
            ("t_s,a\n0,1\n0.1,x\n0.2,3\n", "column `a`"),
            ("t_s,a_sigma\n0,1\n", "missing"),
            ("t_s,a,a_sigma\n0,1,-1\n0.1,1,1\n0.2,1,1\n", "a_sigma"),
        ] {
            let e = Record::parse_csv(text).expect_err(text);
            assert!(e.contains(needle), "{text}: {e}");
        }
    }
}
