//! Values across the boundary: Python arguments as TOML values (for a study written in memory),
//! a summary row as a Python dict, and sampled series as the raw bytes of `float64` arrays.
//!
//! Python values are passed on as they are, as far as TOML can hold them, so that the engine's
//! own reader judges them and its messages name what is wrong: a string where a number belongs
//! is the engine's `invalid type` error at its key, not a conversion error here.
//!
//! References: TOML 1.0 (its value types); the polars `AnyValue` of a summary cell.

use polars::prelude::{AnyValue, DataFrame};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Why a Python value cannot be written as TOML: what it is.
#[derive(Debug)]
pub(crate) struct NotToml {
    /// The Python type's name.
    pub type_name: String,
    /// Where inside the value, below its own key (`.x`, `[2]`); empty for the value itself.
    pub inner: String,
}

/// A Python value as a TOML value: `bool`, `int`, `float` (and anything with `__float__` or
/// `__index__`, such as numpy scalars), `str`, `os.PathLike`, lists and tuples, and dicts with
/// string keys.
pub(crate) fn to_toml(value: &Bound<'_, PyAny>) -> Result<toml::Value, NotToml> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.is_truthy().unwrap_or(false)));
    }
    if value.is_instance_of::<PyInt>()
        && let Ok(i) = value.extract::<i64>()
    {
        return Ok(toml::Value::Integer(i));
    }
    if value.is_instance_of::<PyFloat>()
        && let Ok(x) = value.extract::<f64>()
    {
        return Ok(toml::Value::Float(x));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_string_lossy().into_owned()));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        return dict_to_toml(d).map(toml::Value::Table);
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in value.try_iter().map_err(|_| not_toml(value))?.enumerate() {
            let item = item.map_err(|_| not_toml(value))?;
            items.push(to_toml(&item).map_err(|e| e.within(&format!("[{i}]")))?);
        }
        return Ok(toml::Value::Array(items));
    }
    if let Ok(p) = value.extract::<std::path::PathBuf>() {
        return Ok(toml::Value::String(p.to_string_lossy().into_owned()));
    }
    // numpy and other numeric scalars: an integer type has `__index__`, a real one `__float__`.
    if value.hasattr("__index__").unwrap_or(false)
        && let Ok(i) = value.extract::<i64>()
    {
        return Ok(toml::Value::Integer(i));
    }
    match value.extract::<f64>() {
        Ok(x) => Ok(toml::Value::Float(x)),
        Err(_) => Err(not_toml(value)),
    }
}

/// A dict with string keys as a TOML table.
pub(crate) fn dict_to_toml(d: &Bound<'_, PyDict>) -> Result<toml::Table, NotToml> {
    let mut table = toml::Table::new();
    for (k, v) in d.iter() {
        let Ok(key) = k.extract::<String>() else {
            return Err(not_toml(&k));
        };
        let value = to_toml(&v).map_err(|e| e.within(&format!(".{key}")))?;
        table.insert(key, value);
    }
    Ok(table)
}

fn not_toml(value: &Bound<'_, PyAny>) -> NotToml {
    NotToml {
        type_name: value
            .get_type()
            .name()
            .map_or_else(|_| "object".into(), |n| n.to_string()),
        inner: String::new(),
    }
}

impl NotToml {
    fn within(mut self, step: &str) -> Self {
        self.inner = format!("{step}{}", self.inner);
        self
    }
}

/// Row `i` of a summary table as a dict of column name to value: `float`, `int`, `bool`, `str`,
/// or `None` for an empty cell.
pub(crate) fn row_dict<'py>(
    py: Python<'py>,
    df: &DataFrame,
    i: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for col in df.columns() {
        let cell = col
            .get(i)
            .map_err(|e| crate::errors::internal("reading the summary row", &e))?;
        let value: Bound<'py, PyAny> = match cell {
            AnyValue::Null => py.None().into_bound(py),
            AnyValue::Boolean(b) => PyBool::new(py, b).to_owned().into_any(),
            AnyValue::Float64(x) => PyFloat::new(py, x).into_any(),
            AnyValue::UInt64(n) => n.into_pyobject(py)?.into_any(),
            AnyValue::Int64(n) => n.into_pyobject(py)?.into_any(),
            AnyValue::String(s) => PyString::new(py, s).into_any(),
            AnyValue::StringOwned(s) => PyString::new(py, s.as_str()).into_any(),
            other => PyString::new(py, &other.to_string()).into_any(),
        };
        out.set_item(col.name().as_str(), value)?;
    }
    Ok(out)
}

/// Samples as the native-endian bytes of a `float64` array, for `numpy.frombuffer`: a
/// `bytearray`, so the array is writable without a copy.
pub(crate) fn f64_bytes<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyByteArray> {
    let mut bytes = Vec::with_capacity(values.len() * 8);
    for v in values {
        bytes.extend_from_slice(&v.to_ne_bytes());
    }
    PyByteArray::new(py, &bytes)
}
