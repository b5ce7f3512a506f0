//! Values across the boundary: Python arguments as TOML values (for a study written in memory),
//! a summary row as a Python dict, and sampled series as [`Samples`], which numpy views without
//! a copy.
//!
//! Python values are passed on as they are, as far as TOML can hold them, so that the engine's
//! own reader judges them and its messages name what is wrong: a string where a number belongs
//! is the engine's `invalid type` error at its key, not a conversion error here.
//!
//! References: TOML 1.0 (its value types); the polars `AnyValue` of a summary cell; the numpy
//! manual, "The array interface protocol".

use polars::prelude::{AnyValue, DataFrame};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use speedbump::keypath::{KeyPath, Seg};

/// How deep lists and dicts may nest in one argument, the argument itself counted: a study's
/// values nest a few levels at most (a polyline's points are a list of pairs). The limit keeps
/// a value nested deeper, or one that holds itself, from exhausting the stack.
pub(crate) const MAX_DEPTH: usize = 64;

/// Why a Python value cannot be written as TOML.
#[derive(Debug)]
pub(crate) enum Why {
    /// A value of a type TOML cannot hold: the Python type's name.
    Type(String),
    /// Lists and dicts nested more than [`MAX_DEPTH`] deep.
    TooDeep,
    /// A list or dict that holds itself, directly or further down.
    Cycle,
}

/// Why a Python value cannot be written as TOML, and where inside it.
#[derive(Debug)]
pub(crate) struct NotToml {
    pub why: Why,
    /// Where inside the value, below its own key (`.x`, `[2]`); empty for the value itself.
    pub inner: KeyPath,
}

impl NotToml {
    fn new(why: Why) -> Self {
        NotToml {
            why,
            inner: KeyPath::root(),
        }
    }

    fn within(mut self, step: Seg) -> Self {
        self.inner.0.insert(0, step);
        self
    }

    /// The key it names in the argument `key`, and the message: the value's own place for a
    /// value of the wrong type; for one nested too deep or holding itself, the argument and, in
    /// a dict, the key that holds it (the place further in would repeat one step per level).
    pub(crate) fn describe(&self, key: &str) -> (KeyPath, String) {
        let arg = KeyPath::root().key(key);
        match &self.why {
            Why::Type(name) => (
                arg.join(&self.inner),
                format!(
                    "a `{name}` cannot be given here: expected a number, a string, a list or a \
                     dict"
                ),
            ),
            Why::TooDeep | Why::Cycle => {
                let top = match self.inner.0.first() {
                    Some(Seg::Key(k)) => arg.key(k),
                    _ => arg,
                };
                let message = match self.why {
                    Why::Cycle => format!(
                        "the value holds itself (a list or dict inside itself): lists and dicts \
                         may nest at most {MAX_DEPTH} levels, and none may hold itself"
                    ),
                    _ => format!(
                        "the value nests lists and dicts too deep: at most {MAX_DEPTH} levels, \
                         the argument itself counted"
                    ),
                };
                (top, message)
            }
        }
    }
}

/// A Python value as a TOML value: `bool`, `int`, `float` (and anything with `__float__` or
/// `__index__`, such as numpy scalars), `str`, `os.PathLike`, lists and tuples, and dicts with
/// string keys, nested at most [`MAX_DEPTH`] deep.
pub(crate) fn to_toml(value: &Bound<'_, PyAny>) -> Result<toml::Value, NotToml> {
    Writer::default().value(value)
}

/// A dict with string keys as a TOML table.
pub(crate) fn dict_to_toml(d: &Bound<'_, PyDict>) -> Result<toml::Table, NotToml> {
    Writer::default().dict(d)
}

/// Converts nested values, holding the lists and dicts it is inside.
#[derive(Default)]
struct Writer {
    /// The addresses of the lists, tuples and dicts being converted, outermost first.
    open: Vec<usize>,
}

impl Writer {
    fn value(&mut self, value: &Bound<'_, PyAny>) -> Result<toml::Value, NotToml> {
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
            return self.dict(d).map(toml::Value::Table);
        }
        if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
            self.enter(value)?;
            let mut items = Vec::new();
            for (i, item) in value.try_iter().map_err(|_| not_toml(value))?.enumerate() {
                let item = item.map_err(|_| not_toml(value))?;
                items.push(self.value(&item).map_err(|e| e.within(Seg::Index(i)))?);
            }
            self.open.pop();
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

    fn dict(&mut self, d: &Bound<'_, PyDict>) -> Result<toml::Table, NotToml> {
        self.enter(d.as_any())?;
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let Ok(key) = k.extract::<String>() else {
                return Err(not_toml(&k));
            };
            let value = self
                .value(&v)
                .map_err(|e| e.within(Seg::Key(key.clone())))?;
            table.insert(key, value);
        }
        self.open.pop();
        Ok(table)
    }

    /// Opens the list or dict `value`, refusing one already open (it holds itself) and one
    /// past [`MAX_DEPTH`].
    fn enter(&mut self, value: &Bound<'_, PyAny>) -> Result<(), NotToml> {
        let address = value.as_ptr() as usize;
        if self.open.contains(&address) {
            return Err(NotToml::new(Why::Cycle));
        }
        if self.open.len() >= MAX_DEPTH {
            return Err(NotToml::new(Why::TooDeep));
        }
        self.open.push(address);
        Ok(())
    }
}

fn not_toml(value: &Bound<'_, PyAny>) -> NotToml {
    NotToml::new(Why::Type(
        value
            .get_type()
            .name()
            .map_or_else(|_| "object".into(), |n| n.to_string()),
    ))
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

/// Samples handed to numpy without a copy: `numpy.asarray` reads `__array_interface__` and
/// makes a writable `float64` array over this object's samples, keeping the object alive as
/// the array's base, so the samples are freed with the last array that views them.
#[pyclass(frozen, module = "speedbump._native")]
pub struct Samples {
    /// The engine's samples; never resized, and read here only to be freed.
    values: Vec<f64>,
    /// Where they are, taken once by `as_mut_ptr`, for numpy to read and write through.
    address: usize,
}

impl Samples {
    pub(crate) fn new(mut values: Vec<f64>) -> Self {
        let address = values.as_mut_ptr() as usize;
        Samples { values, address }
    }
}

#[pymethods]
impl Samples {
    /// numpy's array interface (version 3): a C-contiguous 1-D array of native-endian
    /// `float64`, writable.
    #[getter]
    fn __array_interface__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("version", 3)?;
        d.set_item("shape", (self.values.len(),))?;
        let typestr = if cfg!(target_endian = "little") {
            "<f8"
        } else {
            ">f8"
        };
        d.set_item("typestr", typestr)?;
        d.set_item("data", (self.address, false))?;
        Ok(d)
    }

    fn __len__(&self) -> usize {
        self.values.len()
    }
}
