//! The fixed 16-colour palette every frame is drawn with, and the colours of
//! perception added to it for traces whose ego does not perceive perfectly.
//!
//! The rasteriser never blends, so every pixel of a rendered frame is exactly one of
//! these colours; the GIF writer can then index pixels directly instead of
//! quantising, and the HTML page is given the same colours so both look alike. A
//! trace under perfect perception is drawn with [`PALETTE`] only (its GIF keeps the
//! 16-entry table); one with perception uses [`FULL_PALETTE`].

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

/// Buildings that block the ego's sight (occluders).
pub const BUILDING: Rgb = [178, 172, 160];
/// The outline of the ego's sensor range.
pub const SENSOR_RANGE: Rgb = [236, 222, 110];
/// A true vehicle the ego does not perceive (faint).
pub const UNSEEN: Rgb = [112, 106, 96];
/// The front of a true vehicle the ego does not perceive.
pub const UNSEEN_FRONT: Rgb = [138, 132, 120];
/// The outline of a perceived position detected on this step.
pub const PERCEIVED: Rgb = [70, 226, 236];
/// The outline of a perceived position coasting from memory (not detected).
pub const COASTING: Rgb = [236, 110, 236];

/// The colours of perception, after [`PALETTE`]'s in GIF index order.
pub const PERCEPTION_COLOURS: [Rgb; 6] = [
    BUILDING,
    SENSOR_RANGE,
    UNSEEN,
    UNSEEN_FRONT,
    PERCEIVED,
    COASTING,
];

/// [`PALETTE`] followed by [`PERCEPTION_COLOURS`].
pub const FULL_PALETTE: [Rgb; 22] = {
    let mut all = [[0u8; 3]; 22];
    let mut i = 0;
    while i < 22 {
        all[i] = if i < 16 {
            PALETTE[i]
        } else {
            PERCEPTION_COLOURS[i - 16]
        };
        i += 1;
    }
    all
};

/// All colours of a trace under perfect perception, in GIF palette index order.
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
    bytes_of(&PALETTE)
}

/// The colours drawn for a trace: [`PALETTE`], or [`FULL_PALETTE`] when the trace
/// shows `perception`.
pub fn colours(perception: bool) -> &'static [Rgb] {
    if perception {
        &FULL_PALETTE
    } else {
        &PALETTE
    }
}

/// `palette` as `[r, g, b, r, g, b, ...]`.
pub fn bytes_of(palette: &[Rgb]) -> Vec<u8> {
    palette.iter().flatten().copied().collect()
}

/// The index of `colour` in `palette`: exact for its colours, the nearest entry
/// (squared RGB distance) for any other colour.
pub fn index_in(palette: &[Rgb], colour: Rgb) -> u8 {
    let distance = |p: &Rgb| {
        p.iter()
            .zip(colour)
            .map(|(a, b)| (*a as i32 - b as i32).pow(2))
            .sum::<i32>()
    };
    let mut best = 0;
    for (i, p) in palette.iter().enumerate() {
        if *p == colour {
            return i as u8;
        }
        if distance(p) < distance(&palette[best]) {
            best = i;
        }
    }
    best as u8
}

/// The [`PALETTE`] index of `colour`: exact for palette colours, the nearest entry
/// (squared RGB distance) for any other colour.
pub fn index_of(colour: Rgb) -> u8 {
    index_in(&PALETTE, colour)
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

    #[test]
    fn the_full_palette_extends_the_base_with_distinct_colours() {
        assert_eq!(FULL_PALETTE[..16], PALETTE);
        for (i, c) in FULL_PALETTE.iter().enumerate() {
            assert_eq!(index_in(&FULL_PALETTE, *c) as usize, i, "{c:?}");
        }
    }
}
