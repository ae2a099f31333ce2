//! The fixed 16-colour palette every frame is drawn with.
//!
//! The rasteriser never blends, so every pixel of a rendered frame is exactly one of
//! these colours; the GIF writer can then index pixels directly instead of
//! quantising, and the HTML page is given the same colours so both look alike.

use super::raster::Rgb;

/// Grass around the roads.
pub const GRASS: Rgb = [96, 148, 72];
/// Road surface.
pub const ROAD: Rgb = [72, 72, 78];
/// The intersection box (a little lighter than the road).
pub const INTERSECTION: Rgb = [98, 98, 106];
/// Lane and edge markings.
pub const MARKING: Rgb = [236, 236, 236];
/// Fill of a stop region.
pub const STOP_REGION: Rgb = [150, 74, 74];
/// The stop line at the intersection side of a stop region.
pub const STOP_LINE: Rgb = [224, 36, 36];
/// Ego body.
pub const EGO: Rgb = [36, 112, 255];
/// Ego front (heading indicator).
pub const EGO_FRONT: Rgb = [150, 200, 255];
/// Other vehicle body while moving.
pub const OTHER: Rgb = [242, 162, 28];
/// Other vehicle front while moving.
pub const OTHER_FRONT: Rgb = [255, 226, 150];
/// Other vehicle body while stopped (darker).
pub const OTHER_STOPPED: Rgb = [150, 94, 18];
/// Other vehicle front while stopped.
pub const OTHER_STOPPED_FRONT: Rgb = [206, 166, 98];
/// Background of the text bar above the scene; also the vehicle id labels.
pub const BAR: Rgb = [26, 26, 32];
/// Ordinary text.
pub const TEXT: Rgb = [240, 240, 240];
/// Outcome text for a success.
pub const SUCCESS: Rgb = [84, 222, 104];
/// Outcome text for a collision, violation or timeout.
pub const FAILURE: Rgb = [255, 92, 80];

/// All colours, in GIF palette index order.
pub const PALETTE: [Rgb; 16] = [
    GRASS,
    ROAD,
    INTERSECTION,
    MARKING,
    STOP_REGION,
    STOP_LINE,
    EGO,
    EGO_FRONT,
    OTHER,
    OTHER_FRONT,
    OTHER_STOPPED,
    OTHER_STOPPED_FRONT,
    BAR,
    TEXT,
    SUCCESS,
    FAILURE,
];

/// The palette as `[r, g, b, r, g, b, ...]`, the layout GIF expects.
pub fn palette_bytes() -> Vec<u8> {
    PALETTE.iter().flatten().copied().collect()
}

/// The palette index of `colour`: exact for palette colours, the nearest entry
/// (squared RGB distance) for any other colour.
pub fn index_of(colour: Rgb) -> u8 {
    let distance = |p: &Rgb| {
        p.iter()
            .zip(colour)
            .map(|(a, b)| (*a as i32 - b as i32).pow(2))
            .sum::<i32>()
    };
    let mut best = 0;
    for (i, p) in PALETTE.iter().enumerate() {
        if *p == colour {
            return i as u8;
        }
        if distance(p) < distance(&PALETTE[best]) {
            best = i;
        }
    }
    best as u8
}

/// `#rrggbb` for CSS and canvas.
pub fn css(colour: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", colour[0], colour[1], colour[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_colours_are_distinct_and_map_to_themselves() {
        for (i, c) in PALETTE.iter().enumerate() {
            assert_eq!(index_of(*c) as usize, i, "{c:?}");
        }
        assert_eq!(index_of([250, 250, 250]), 13, "near-white maps to TEXT");
        assert_eq!(css(STOP_LINE), "#e02424");
    }
}
