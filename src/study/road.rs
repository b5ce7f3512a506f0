//! `[road]`: the ISO 8608 rough road a study's cases cross (docs/physics.md section 14).

use super::RoadSpec;
use super::check::Range;
use super::raw::RawRoad;
use super::source::{InputError, Source};
use crate::keypath::KeyPath;
use crate::road::iso8608::{DEFAULT_BAND, DEFAULT_DX, RoughRoad};

/// The road of `[road]`, `None` when the study has none (a flat road).
pub fn resolve(src: &Source, raw: Option<&RawRoad>) -> Result<Option<RoadSpec>, InputError> {
    let Some(r) = raw else {
        return Ok(None);
    };
    let key = KeyPath::root().key("road");
    let mut rough = match (&r.iso8608, r.gd_n0) {
        (Some(class), None) => RoughRoad::class(class).ok_or_else(|| {
            src.error(
                key.key("iso8608"),
                format!(
                    "unknown ISO 8608 class `{class}`: use {}",
                    RoughRoad::class_names()
                ),
            )
        })?,
        (None, Some(gd)) => RoughRoad {
            gd_n0: Range::above(0.0)
                .unit("m³")
                .check(src, key.key("gd_n0"), gd)?,
            w: 2.0,
            band: DEFAULT_BAND,
        },
        (Some(_), Some(_)) => {
            return Err(src.error(
                key.key("gd_n0"),
                "give the roughness once: a class (`iso8608`) or `gd_n0`, not both",
            ));
        }
        (None, None) => {
            return Err(src.error(
                key,
                "`[road]` needs its roughness: `iso8608 = \"A\"` to \"H\", or `gd_n0` (m³)",
            ));
        }
    };
    if let Some(w) = r.w {
        rough.w = Range::open_closed(0.0, 5.0).check(src, key.key("w"), w)?;
    }
    if let Some(band) = &r.band {
        let [lo, hi] = band[..] else {
            return Err(src.error(
                key.key("band"),
                format!(
                    "{} values: give the band as [n_lo, n_hi], cycles/m",
                    band.len()
                ),
            ));
        };
        rough.band = (lo, hi);
    }
    rough
        .validate(DEFAULT_DX)
        .map_err(|e| src.error(key.key("band"), e))?;
    let approach = Range::closed(0.0, 1000.0).unit("m").check(
        src,
        key.key("approach"),
        r.approach.unwrap_or(30.0),
    )?;
    Ok(Some(RoadSpec { rough, approach }))
}
