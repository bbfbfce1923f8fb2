//! Connected components and binarisation drawn as ASCII pictures (`rocktrack-testkit`):
//! inputs are masks (`#`/`.`) or digit images, expected outputs label images in canonical
//! order (`1` is the blob whose first pixel comes first in raster order).

use rocktrack_segment::{
    Connectivity, Histogram, PercentileLevels, TailFraction, ThresholdMode, binarize,
    connected_components, percentile_levels,
};
use rocktrack_testkit::{labels_to_ascii, mask_from_ascii, mask_to_ascii, u8_from_ascii};

#[track_caller]
fn check(input: &str, conn: Connectivity, expected: &str) {
    let mask = mask_from_ascii(input);
    let c = connected_components(mask.view(), conn);
    let want: Vec<&str> = expected
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    assert_eq!(labels_to_ascii(c.labels.view()), want.join("\n"));
}

#[test]
fn single_pixel() {
    check(".#.\n...", Connectivity::Eight, ".1.\n...");
}

#[test]
fn diagonal_chain_splits_only_under_four_connectivity() {
    let input = "
        #...
        .#..
        ..#.
        ...#
    ";
    check(input, Connectivity::Eight, "1...\n.1..\n..1.\n...1");
    check(input, Connectivity::Four, "1...\n.2..\n..3.\n...4");
}

#[test]
fn ring_with_island_in_its_hole() {
    check(
        "
        #####..
        #...#..
        #.#.#.#
        #...#..
        #####..
        ",
        Connectivity::Eight,
        "
        11111..
        1...1..
        1.2.1.3
        1...1..
        11111..
        ",
    );
}

#[test]
fn merges_found_late_keep_raster_order() {
    // The right arm of the W meets the left one only on the last row; the loner at the top
    // right starts after the left arm but before the middle arm in raster order.
    check(
        "
        #.#.#.#
        #.#.#..
        #.#.#..
        #######
        ",
        Connectivity::Four,
        "
        1.1.1.2
        1.1.1..
        1.1.1..
        1111111
        ",
    );
}

#[test]
fn blobs_on_every_image_edge() {
    check(
        "
        ##..##
        ......
        #....#
        #....#
        ......
        ..##..
        ",
        Connectivity::Eight,
        "
        11..22
        ......
        3....4
        3....4
        ......
        ..55..
        ",
    );
}

#[test]
fn both_tails_of_a_digit_image() {
    let img = u8_from_ascii(
        "
        55555555
        51155595
        51155595
        55555555
        ",
        20,
    );
    let hist = Histogram::from_u8(img.view());
    let levels = percentile_levels(&hist, TailFraction::from_ratio(1, 8).unwrap());
    // 32 pixels, k = 4: the four 20s are the dark tail, the two 180s fill only half of the
    // bright tail, so t1 = 100 and the whole frame is bright: a soil-only frame.
    assert_eq!(levels, PercentileLevels { t0: 20, t1: 100 });
    let levels = percentile_levels(&hist, TailFraction::from_ratio(1, 16).unwrap());
    assert_eq!(levels, PercentileLevels { t0: 20, t1: 180 });
    let mask = binarize(img.view(), levels, ThresholdMode::BothTails);
    assert_eq!(
        mask_to_ascii(mask.view()),
        "........\n.##...#.\n.##...#.\n........"
    );
}
