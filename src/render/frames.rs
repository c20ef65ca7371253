//! Frame encodings for files: RGB as is, depth as 16-bit millimetres, segmentation as a stable
//! colour per owner (object, wall, door, ...).

/// Depth in metres → 16-bit grey values in millimetres (saturating at 65.535 m).
pub fn depth_to_mm(depth: &[f32]) -> Vec<u16> {
    depth
        .iter()
        .map(|&d| (d.max(0.0) * 1000.0).round().min(65535.0) as u16)
        .collect()
}

/// A stable, well-spread colour for a name (FNV-1a hash → HSV with high saturation); never
/// black, which marks the background.
pub fn name_colour(name: &str) -> [u8; 3] {
    let h = (crate::hash::fnv1a(name.as_bytes()) >> 16) as u32;
    let hue = (h % 360) as f32;
    let sat = 0.55 + ((h >> 9) % 40) as f32 / 100.0;
    let val = 0.6 + ((h >> 17) % 40) as f32 / 100.0;
    hsv(hue, sat, val)
}

fn hsv(h: f32, s: f32, v: f32) -> [u8; 3] {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let q = |u: f32| (((u + m) * 255.0).round() as u8).max(1);
    [q(r), q(g), q(b)]
}

/// Parses `WxH` (e.g. `224x224`).
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size '{s}' is not WxH (e.g. 224x224)"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| (1..=8192).contains(&n))
            .ok_or_else(|| format!("size '{s}': '{v}' is not a whole number in 1..=8192"))
    };
    Ok((p(w)?, p(h)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_or_explain() {
        assert_eq!(parse_size("224x224"), Ok((224, 224)));
        assert_eq!(parse_size("400X300"), Ok((400, 300)));
        assert!(parse_size("224").unwrap_err().contains("not WxH"));
        assert!(parse_size("0x10").unwrap_err().contains("'0'"));
    }

    #[test]
    fn depth_is_millimetres() {
        assert_eq!(depth_to_mm(&[0.0, 1.2345, 100.0]), vec![0, 1235, 65535]);
    }

    #[test]
    fn name_colours_match_their_fixed_vectors() {
        // fixed vectors: saved segmentation frames must keep their colours across versions
        assert_eq!(name_colour("obj_0001"), [40, 40, 184]);
        assert_eq!(name_colour("obj_0002"), [214, 93, 245]);
        assert_eq!(name_colour("wall"), [56, 137, 242]);
        assert_eq!(name_colour(""), [158, 62, 43]);
    }
}
