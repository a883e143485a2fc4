//! One colour per robot, shared by the SVG figures (`figures.rs`) and the
//! replay page (`replay.rs` hands the list to the page): robot i is drawn
//! in `ROBOT_COLOURS[i % len]` everywhere. Ten colours that stay distinct
//! on white and on the page's light background (the Tableau 10 set).

/// sRGB, 0-255.
pub const ROBOT_COLOURS: [(u8, u8, u8); 10] = [
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
];

/// Robot i's colour.
pub fn robot(i: usize) -> (u8, u8, u8) {
    ROBOT_COLOURS[i % ROBOT_COLOURS.len()]
}
