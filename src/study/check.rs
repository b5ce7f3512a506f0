//! Checks shared by every input file: a valid range that tests a value and describes itself,
//! compact numbers for messages, names, and the engine's input limits.
//!
//! A [`Range`] is the single statement of what is valid for a key: the same value is the test
//! ([`Range::contains`]) and the text of the rejection ([`Range::check`]), so the two cannot
//! drift apart. Messages read `<value> is out of range: <range>`, e.g.
//! `0.02 is out of range: 0 < dt <= 0.01 s`.
//!
//! Numbers in messages are written by [`num`]: the shortest decimal that reads back as the
//! number when it has at most 6 significant digits (so a value is quoted as it was written),
//! else the number rounded to 4 significant digits (a computed limit); in plain notation when
//! `1e-4 <= |x| < 1e6`, in scientific notation otherwise (`1e308`, `2.5e-9`, `1.368e11`).
//!
//! References: `studies/README.md` documents every key's range.

use std::fmt;

use super::source::{InputError, Source};
use crate::keypath::KeyPath;

/// Highest speed a study may ask for, km/h. Weigh-station approaches are slow; the limit only
/// catches unit mistakes (m/s for km/h would not trip it, a typo of 70 for 7.0 would not either,
/// but 700 would).
pub const MAX_SPEED_KMH: f64 = 200.0;

/// Largest payload fraction: overloaded trucks are what scales are for, so up to twice rated.
pub const MAX_PAYLOAD_FRACTION: f64 = 2.0;

/// The valid crossing speeds, km/h: `0 < speed <= 200 km/h`.
pub fn speed_range() -> Range {
    Range::open_closed(0.0, MAX_SPEED_KMH)
        .named("speed")
        .unit("km/h")
}

/// A number for a message: see the module header for the rule.
///
/// ```
/// use speedbump::study::check::num;
/// assert_eq!(num(0.01), "0.01");
/// assert_eq!(num(3600.0), "3600");
/// assert_eq!(num(1e308), "1e308");
/// assert_eq!(num(1e-9), "1e-9");
/// assert_eq!(num(2.6e6), "2.6e6");
/// assert_eq!(num(0.38 / (7.0 / 3.6) / 10.0), "0.01954");
/// assert_eq!(num(136_800_000_011.0), "1.368e11");
/// assert_eq!(num(-3.6), "-3.6");
/// ```
pub fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    // `{:e}` is the shortest round-trip decimal in scientific form: its mantissa's digits are the
    // significant digits.
    let shortest = format!("{x:e}");
    let digits = shortest
        .split('e')
        .next()
        .unwrap_or("")
        .chars()
        .filter(char::is_ascii_digit)
        .count();
    let x = if digits <= 6 {
        x
    } else {
        format!("{x:.3e}").parse().unwrap_or(x)
    };
    if (1e-4..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// An end of a range, or a value out of it, as [`num`] writes it, except a whole number that
/// [`num`] would round (`4294967295`, not `4.295e9`): an end and a whole input are exact.
fn end(x: f64) -> String {
    let shown = num(x);
    if x.fract() == 0.0 && x.abs() < 9.0e15 && shown.parse() != Ok(x) {
        format!("{x}")
    } else {
        shown
    }
}

/// One end of a [`Range`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum End {
    /// The end itself is outside.
    Open(f64),
    /// The end itself is inside.
    Closed(f64),
}

/// A set of valid values of a key, finite numbers between optional ends, with the name and unit
/// its description uses.
///
/// ```
/// use speedbump::study::check::Range;
/// let dt = Range::open_closed(0.0, 0.01).unit("s");
/// assert!(dt.contains(0.01) && !dt.contains(0.0) && !dt.contains(f64::NAN));
/// assert_eq!(dt.describe("dt"), "0 < dt <= 0.01 s");
/// assert_eq!(Range::above(0.0).describe("weight"), "weight > 0");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    lo: Option<End>,
    hi: Option<End>,
    name: Option<String>,
    unit: &'static str,
    note: Option<String>,
}

impl Range {
    fn new(lo: Option<End>, hi: Option<End>) -> Self {
        Self {
            lo,
            hi,
            name: None,
            unit: "",
            note: None,
        }
    }

    /// Any finite number.
    pub fn finite() -> Self {
        Self::new(None, None)
    }

    /// `x > lo`.
    pub fn above(lo: f64) -> Self {
        Self::new(Some(End::Open(lo)), None)
    }

    /// `x >= lo`.
    pub fn at_least(lo: f64) -> Self {
        Self::new(Some(End::Closed(lo)), None)
    }

    /// `x < hi`.
    pub fn below(hi: f64) -> Self {
        Self::new(None, Some(End::Open(hi)))
    }

    /// `x <= hi`.
    pub fn at_most(hi: f64) -> Self {
        Self::new(None, Some(End::Closed(hi)))
    }

    /// `lo < x < hi`.
    pub fn open(lo: f64, hi: f64) -> Self {
        Self::new(Some(End::Open(lo)), Some(End::Open(hi)))
    }

    /// `lo <= x <= hi`.
    pub fn closed(lo: f64, hi: f64) -> Self {
        Self::new(Some(End::Closed(lo)), Some(End::Closed(hi)))
    }

    /// `lo < x <= hi`.
    pub fn open_closed(lo: f64, hi: f64) -> Self {
        Self::new(Some(End::Open(lo)), Some(End::Closed(hi)))
    }

    /// `lo <= x < hi`.
    pub fn closed_open(lo: f64, hi: f64) -> Self {
        Self::new(Some(End::Closed(lo)), Some(End::Open(hi)))
    }

    /// The unit written after the upper (or only) end: `s`, `m`, `km/h`.
    pub fn unit(mut self, unit: &'static str) -> Self {
        self.unit = unit;
        self
    }

    /// The name the description uses instead of the key's own (`speed` for `speeds_kmh`).
    pub fn named(mut self, name: &str) -> Self {
        self.name = Some(name.to_owned());
        self
    }

    /// Why the range is what it is, written after it: `dt <= 0.01954 s, <note>`.
    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }

    /// Whether the range has a lower and an upper end.
    pub fn ends(&self) -> (bool, bool) {
        (self.lo.is_some(), self.hi.is_some())
    }

    /// Whether `x` is a finite number inside the range.
    pub fn contains(&self, x: f64) -> bool {
        let lo_ok = match self.lo {
            None => true,
            Some(End::Open(lo)) => x > lo,
            Some(End::Closed(lo)) => x >= lo,
        };
        let hi_ok = match self.hi {
            None => true,
            Some(End::Open(hi)) => x < hi,
            Some(End::Closed(hi)) => x <= hi,
        };
        x.is_finite() && lo_ok && hi_ok
    }

    /// The range in words for a value called `name`: `0 < dt <= 0.01 s`.
    pub fn describe(&self, name: &str) -> String {
        let name = self.name.as_deref().unwrap_or(name);
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let sign = |e: End, below: bool| match (e, below) {
            (End::Open(x), true) => ("<", x),
            (End::Closed(x), true) => ("<=", x),
            (End::Open(x), false) => (">", x),
            (End::Closed(x), false) => (">=", x),
        };
        let text = match (self.lo, self.hi) {
            (None, None) => "a finite number".to_owned(),
            (Some(lo), None) => {
                let (op, x) = sign(lo, false);
                format!("{name} {op} {}{unit}", end(x))
            }
            (None, Some(hi)) => {
                let (op, x) = sign(hi, true);
                format!("{name} {op} {}{unit}", end(x))
            }
            (Some(lo), Some(hi)) => {
                let ((lo_op, a), (hi_op, b)) = (sign(lo, true), sign(hi, true));
                format!("{} {lo_op} {name} {hi_op} {}{unit}", end(a), end(b))
            }
        };
        match &self.note {
            Some(note) => format!("{text}, {note}"),
            None => text,
        }
    }

    /// `value` if it is in the range, else an error at `key`:
    /// `<value> is out of range: <range>`, the range named after the key's last name.
    pub fn check(&self, src: &Source, key: KeyPath, value: f64) -> Result<f64, InputError> {
        if self.contains(value) {
            return Ok(value);
        }
        let name = key.last_key().unwrap_or("value").to_owned();
        Err(src.error(key, self.out_of_range(value, &name)))
    }

    /// A whole number `value` if it is in the range, as a count or an index (the range must
    /// exclude negative numbers).
    pub fn check_whole(&self, src: &Source, key: KeyPath, value: i64) -> Result<usize, InputError> {
        // Beyond 2^53 a whole number is not exact as f64; every range here ends far below.
        self.check(src, key.clone(), value as f64)?;
        usize::try_from(value).map_err(|_| {
            let name = key.last_key().unwrap_or("value").to_owned();
            src.error(key, self.out_of_range(value as f64, &name))
        })
    }

    /// The message for `value`: `<value> is out of range: <range>`; the value in full where
    /// [`num`]'s rounding would show it inside the range (`5.0000001`, not `5`, against `<= 5`).
    pub fn out_of_range(&self, value: f64, name: &str) -> String {
        let shown = end(value);
        let shown = if shown.parse().is_ok_and(|v| self.contains(v)) {
            format!("{value}")
        } else {
            shown
        };
        format!("{shown} is out of range: {}", self.describe(name))
    }
}

impl fmt::Display for Range {
    /// The range for a value called `value`, or by the name given with [`Range::named`].
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe("value"))
    }
}

/// A study or calibration name names its results folder: letters, digits, `-`, `_`.
pub fn check_name(src: &Source, name: &str) -> Result<(), InputError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        Ok(())
    } else {
        Err(src.error(
            KeyPath::root().key("name"),
            format!(
                "`{name}` names the results folder: use 1 or more of the letters a-z, A-Z, \
                 digits, `-` and `_`"
            ),
        ))
    }
}

/// A list that must have at least one entry.
pub fn non_empty(src: &Source, key: KeyPath, len: usize) -> Result<(), InputError> {
    if len == 0 {
        Err(src.error(key, "the list is empty: give at least one entry"))
    } else {
        Ok(())
    }
}

/// The key of the `j`-th value of `key`: indexed when the key holds a list or a range.
pub fn value_key(key: &KeyPath, swept: bool, j: usize) -> KeyPath {
    if swept { key.index(j) } else { key.clone() }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A value just past an end is written in full, never rounded onto the end it passes; a
    /// whole-number end is written whole.
    #[test]
    fn a_value_just_out_of_range_is_not_rounded_into_it() {
        let r = Range::closed(0.0, 5.0);
        assert_eq!(
            r.out_of_range(5.0000001, "x"),
            "5.0000001 is out of range: 0 <= x <= 5"
        );
        assert_eq!(
            r.out_of_range(7.25, "x"),
            "7.25 is out of range: 0 <= x <= 5"
        );
        let seed = Range::closed(0.0, f64::from(u32::MAX));
        assert_eq!(
            seed.out_of_range(4_294_967_297.0, "seed"),
            "4294967297 is out of range: 0 <= seed <= 4294967295"
        );
        assert_eq!(
            Range::at_most(1e7).out_of_range(2e7, "n"),
            "2e7 is out of range: n <= 1e7"
        );
    }
}
