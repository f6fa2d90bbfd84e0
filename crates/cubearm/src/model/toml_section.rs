//! One table of a TOML file being read: typed getters with unit suffixes, errors that name the
//! key with its path, and a check for keys nobody read.

use crate::error::{Error, Result};
use nalgebra::Vector3;
use toml::{Table, Value};

/// Key suffixes of one quantity and their factors to SI, e.g. `[("", 1.0), ("_deg", pi/180)]`.
pub(super) type Units = &'static [(&'static str, f64)];

/// One table of the file being read: keys are removed as they are read, so that whatever is
/// left at the end is unknown.
pub(super) struct Section<'o> {
    pub(super) origin: &'o str,
    pub(super) path: String,
    pub(super) table: Table,
}

impl<'o> Section<'o> {
    pub(super) fn err(&self, key: &str, message: impl Into<String>) -> Error {
        let key = if self.path.is_empty() {
            key.to_string()
        } else if key.is_empty() {
            self.path.clone()
        } else if self.path.ends_with(')') {
            // a joint's own keys read "joint 4 (joint4) d", its tables' "joint 4 (joint4) link.mass"
            format!("{} {key}", self.path)
        } else {
            format!("{}.{key}", self.path)
        };
        Error::Model {
            origin: self.origin.to_string(),
            key,
            message: message.into(),
        }
    }

    pub(super) fn number_value(&self, key: &str, v: &Value) -> Result<f64> {
        let x = match v {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(self.err(key, format!("expected a number, got {}", other.type_str())))
            }
        };
        if !x.is_finite() {
            return Err(self.err(key, format!("must be finite, got {x}")));
        }
        Ok(x)
    }

    /// The key among `base + suffix` for the given units; converted to SI.
    pub(super) fn pick(
        &mut self,
        base: &str,
        units: Units,
    ) -> Result<Option<(String, Value, f64)>> {
        let present: Vec<(String, f64)> = units
            .iter()
            .map(|(s, f)| (format!("{base}{s}"), *f))
            .filter(|(k, _)| self.table.contains_key(k))
            .collect();
        match present.len() {
            0 => Ok(None),
            1 => {
                let (k, f) = present.into_iter().next().expect("one key");
                let v = self.table.remove(&k).expect("present");
                Ok(Some((k, v, f)))
            }
            _ => {
                let names: Vec<&str> = present.iter().map(|(k, _)| k.as_str()).collect();
                Err(self.err(base, format!("give one of {names:?}, not several")))
            }
        }
    }

    pub(super) fn missing(&self, base: &str, units: Units) -> Error {
        let names: Vec<String> = units.iter().map(|(s, _)| format!("{base}{s}")).collect();
        if names.len() == 1 {
            self.err(base, "missing")
        } else {
            self.err(base, format!("missing (give one of {names:?})"))
        }
    }

    pub(super) fn opt_quantity(&mut self, base: &str, units: Units) -> Result<Option<f64>> {
        match self.pick(base, units)? {
            None => Ok(None),
            Some((k, v, f)) => Ok(Some(self.number_value(&k, &v)? * f)),
        }
    }

    pub(super) fn quantity(&mut self, base: &str, units: Units) -> Result<f64> {
        self.opt_quantity(base, units)?
            .ok_or_else(|| self.missing(base, units))
    }

    pub(super) fn opt_vec3(&mut self, base: &str, units: Units) -> Result<Option<Vector3<f64>>> {
        let Some((k, v, f)) = self.pick(base, units)? else {
            return Ok(None);
        };
        let arr = match &v {
            Value::Array(a) if a.len() == 3 => a,
            Value::Array(a) => {
                return Err(self.err(&k, format!("expected 3 numbers, got {}", a.len())))
            }
            other => {
                return Err(self.err(&k, format!("expected 3 numbers, got {}", other.type_str())))
            }
        };
        let mut out = Vector3::zeros();
        for (i, x) in arr.iter().enumerate() {
            out[i] = self.number_value(&format!("{k}[{i}]"), x)? * f;
        }
        Ok(Some(out))
    }

    pub(super) fn vec3(&mut self, base: &str, units: Units) -> Result<Vector3<f64>> {
        self.opt_vec3(base, units)?
            .ok_or_else(|| self.missing(base, units))
    }

    pub(super) fn opt_string(&mut self, key: &str) -> Result<Option<String>> {
        match self.table.remove(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(other) => {
                Err(self.err(key, format!("expected a string, got {}", other.type_str())))
            }
        }
    }

    pub(super) fn string(&mut self, key: &str) -> Result<String> {
        self.opt_string(key)?
            .ok_or_else(|| self.err(key, "missing"))
    }

    pub(super) fn sub(&mut self, key: &str, path: String) -> Result<Option<Section<'o>>> {
        match self.table.remove(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(Section {
                origin: self.origin,
                path,
                table: t,
            })),
            Some(other) => {
                Err(self.err(key, format!("expected a table, got {}", other.type_str())))
            }
        }
    }

    pub(super) fn tables(
        &mut self,
        key: &str,
        path: impl Fn(usize) -> String,
    ) -> Result<Vec<Section<'o>>> {
        match self.table.remove(key) {
            None => Ok(Vec::new()),
            Some(Value::Array(items)) => items
                .into_iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => Ok(Section {
                        origin: self.origin,
                        path: path(i),
                        table: t,
                    }),
                    other => Err(self.err(
                        key,
                        format!("item {} must be a table, got {}", i + 1, other.type_str()),
                    )),
                })
                .collect(),
            Some(other) => Err(self.err(
                key,
                format!(
                    "expected an array of tables ([[{key}]]), got {}",
                    other.type_str()
                ),
            )),
        }
    }

    /// Whether any of the keys `base + suffix` is present.
    pub(super) fn has(&self, base: &str, units: Units) -> bool {
        units
            .iter()
            .any(|(s, _)| self.table.contains_key(&format!("{base}{s}")))
    }

    /// Fails on any key that was not read.
    pub(super) fn finish(self, known: &[&str]) -> Result<()> {
        if let Some(k) = self.table.keys().next() {
            return Err(self.err(
                k,
                format!("unknown key; known keys here: {}", known.join(", ")),
            ));
        }
        Ok(())
    }
}
