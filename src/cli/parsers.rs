//! The parsers of the flags' values: each takes the flag's text and returns the value or the
//! message clap prints after the flag's name.

use glam::DVec3;
use planar_reflector::scene::MAX_COORDINATE;

use planar_reflector::reference;

pub(crate) fn parse_spp(s: &str) -> Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if reference::sampling::strata(n).is_some() && n <= reference::MAX_SPP => Ok(n),
        _ => Err(format!(
            "expected a square number of samples from 1 to {} (1, 4, 16, 64, 256, ...), got {s:?}",
            reference::MAX_SPP
        )),
    }
}

pub(crate) fn parse_budget(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("expected a positive number of pixels, got {s:?}")),
    }
}

pub(crate) fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let err = || format!("expected WIDTHxHEIGHT such as 860x540, got {s:?}");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let w: u32 = w.trim().parse().map_err(|_| err())?;
    let h: u32 = h.trim().parse().map_err(|_| err())?;
    if w == 0 || h == 0 || w > 8192 || h > 8192 {
        return Err(format!("each side must be 1 to 8192, got {s:?}"));
    }
    Ok((w, h))
}

/// A position `X,Y,Z`, in f64 as the scene keeps positions.
pub(crate) fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let parts: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected X,Y,Z such as 0,0,1, got {s:?}"))?;
    match parts[..] {
        [_, _, _] if parts.iter().any(|c| c.abs() > MAX_COORDINATE) => Err(format!(
            "expected coordinates within {MAX_COORDINATE:e} of the origin, got {s:?}"
        )),
        [x, y, z] if parts.iter().all(|c| c.is_finite()) => Ok(DVec3::new(x, y, z)),
        _ => Err(format!("expected three finite numbers X,Y,Z, got {s:?}")),
    }
}

pub(crate) fn parse_positive(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!("expected a positive number, got {s:?}")),
    }
}

pub(crate) fn parse_mirror_size(s: &str) -> Result<(f32, f32), String> {
    let err = || format!("expected WIDTHxDEPTH such as 4x4, got {s:?}");
    let (w, d) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let w = parse_positive(w.trim()).map_err(|_| err())?;
    let d = parse_positive(d.trim()).map_err(|_| err())?;
    Ok((w, d))
}

pub(crate) fn parse_tilt(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.abs() < 90.0 => Ok(t),
        _ => Err(format!(
            "expected degrees strictly between -90 and 90, got {s:?}"
        )),
    }
}

pub(crate) fn parse_unit(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(a) if (0.0..=1.0).contains(&a) => Ok(a),
        _ => Err(format!("expected a number from 0 to 1, got {s:?}")),
    }
}

pub(crate) fn parse_reflection_scale(s: &str) -> Result<f32, String> {
    let range = planar_reflector::plan::REFLECTION_SCALES;
    match s.parse::<f32>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => Err(format!(
            "expected a number from {} to {}, got {s:?}",
            range.start(),
            range.end()
        )),
    }
}

pub(crate) fn parse_fov(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(f) if f > 0.0 && f < 180.0 => Ok(f),
        _ => Err(format!("expected degrees between 0 and 180, got {s:?}")),
    }
}
