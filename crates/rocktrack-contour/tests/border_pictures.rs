//! ASCII-picture tests of the border follower: tiny masks drawn as text (`#` foreground, `.`
//! background), contours rendered back to text (one block per contour in output order: its kind
//! and links, its points, and a picture with the start point `S`, the other contour points `o`
//! and the remaining foreground `#`).

use std::fmt::Write;

use ndarray::Array2;
use rocktrack_contour::{ChainApprox, Contour, RetrievalMode, find_contours};
use rocktrack_testkit::mask_from_ascii;

fn link(l: Option<usize>) -> String {
    l.map_or("-".to_string(), |i| i.to_string())
}

fn render(mask: &Array2<bool>, contours: &[Contour]) -> String {
    let mut out = String::new();
    for (i, c) in contours.iter().enumerate() {
        writeln!(
            out,
            "{i} {:?} parent={} child={} next={} prev={}",
            c.kind,
            link(c.parent),
            link(c.first_child),
            link(c.next),
            link(c.previous)
        )
        .unwrap();
        let pts: Vec<String> = c
            .points
            .iter()
            .map(|p| format!("{},{}", p.x, p.y))
            .collect();
        writeln!(out, "  {}", pts.join(" ")).unwrap();
        let (h, w) = mask.dim();
        for y in 0..h {
            out.push_str("  ");
            for x in 0..w {
                let on = c
                    .points
                    .iter()
                    .position(|p| p.x == x as i32 && p.y == y as i32);
                out.push(match (on, mask[[y, x]]) {
                    (Some(0), _) => 'S',
                    (Some(_), _) => 'o',
                    (None, true) => '#',
                    (None, false) => '.',
                });
            }
            out.push('\n');
        }
    }
    out
}

#[track_caller]
fn check(picture: &str, mode: RetrievalMode, approx: ChainApprox, expected: &str) {
    let mask = mask_from_ascii(picture);
    let got = render(&mask, &find_contours(mask.view(), mode, approx));
    let want: String = expected
        .lines()
        .map(str::trim_end)
        .filter(|l| !l.trim().is_empty())
        .map(|l| format!("{}\n", l.strip_prefix("        ").unwrap_or(l)))
        .collect();
    assert_eq!(got, want, "\n--- got ---\n{got}--- want ---\n{want}");
}

use ChainApprox::{None as All, Simple};
use RetrievalMode::{CComp, External, List, Tree};

#[test]
fn single_pixel_is_a_one_point_contour() {
    check(
        "
        ...
        .#.
        ...
        ",
        Tree,
        All,
        "
        0 Outer parent=- child=- next=- prev=-
          1,1
          ...
          .S.
          ...
        ",
    );
}

#[test]
fn one_pixel_line_is_traced_out_and_back() {
    check(
        "
        .....
        .###.
        .....
        ",
        Tree,
        All,
        "
        0 Outer parent=- child=- next=- prev=-
          1,1 2,1 3,1 2,1
          .....
          .Soo.
          .....
        ",
    );
    // SIMPLE keeps the two turning points of a vertical line.
    check(
        "
        ....
        .#..
        .#..
        .#..
        ....
        ",
        List,
        Simple,
        "
        0 Outer parent=- child=- next=- prev=-
          1,1 1,3
          ....
          .S..
          .#..
          .o..
          ....
        ",
    );
}

#[test]
fn ring_with_hole() {
    // The outer border runs down the left side first; the hole border starts left of the
    // hole's first pixel, runs clockwise and cuts the corners (background is 4-connected).
    check(
        "
        ......
        .####.
        .#..#.
        .####.
        ......
        ",
        Tree,
        All,
        "
        0 Outer parent=- child=1 next=- prev=-
          1,1 1,2 1,3 2,3 3,3 4,3 4,2 4,1 3,1 2,1
          ......
          .Sooo.
          .o..o.
          .oooo.
          ......
        1 Hole parent=0 child=- next=- prev=-
          1,2 2,1 3,1 4,2 3,3 2,3
          ......
          .#oo#.
          .S..o.
          .#oo#.
          ......
        ",
    );
}

const ISLAND: &str = "
    #####
    #...#
    #.#.#
    #...#
    #####
";

#[test]
fn island_in_a_hole() {
    check(
        ISLAND,
        Tree,
        Simple,
        "
        0 Outer parent=- child=1 next=- prev=-
          0,0 0,4 4,4 4,0
          S###o
          #...#
          #.#.#
          #...#
          o###o
        1 Hole parent=0 child=2 next=- prev=-
          0,1 1,0 3,0 4,1 4,3 3,4 1,4 0,3
          #o#o#
          S...o
          #.#.#
          o...o
          #o#o#
        2 Outer parent=1 child=- next=- prev=-
          2,2
          #####
          #...#
          #.S.#
          #...#
          #####
        ",
    );
    // CCOMP: the island becomes top level; top-level contours in reverse discovery order.
    check(
        ISLAND,
        CComp,
        Simple,
        "
        0 Outer parent=- child=- next=1 prev=-
          2,2
          #####
          #...#
          #.S.#
          #...#
          #####
        1 Outer parent=- child=2 next=- prev=0
          0,0 0,4 4,4 4,0
          S###o
          #...#
          #.#.#
          #...#
          o###o
        2 Hole parent=1 child=- next=- prev=-
          0,1 1,0 3,0 4,1 4,3 3,4 1,4 0,3
          #o#o#
          S...o
          #.#.#
          o...o
          #o#o#
        ",
    );
    // EXTERNAL ignores the hole and everything inside it.
    check(
        ISLAND,
        External,
        Simple,
        "
        0 Outer parent=- child=- next=- prev=-
          0,0 0,4 4,4 4,0
          S###o
          #...#
          #.#.#
          #...#
          o###o
        ",
    );
}

const EDGES: &str = "
    ...##..
    #......
    #.....#
    ......#
    .......
    ..###..
";

#[test]
fn blobs_on_each_image_edge_get_complete_contours() {
    // Top, left, right and bottom edge blobs, listed in reverse discovery order.
    check(
        EDGES,
        External,
        All,
        "
        0 Outer parent=- child=- next=1 prev=-
          2,5 3,5 4,5 3,5
          ...##..
          #......
          #.....#
          ......#
          .......
          ..Soo..
        1 Outer parent=- child=- next=2 prev=0
          6,2 6,3
          ...##..
          #......
          #.....S
          ......o
          .......
          ..###..
        2 Outer parent=- child=- next=3 prev=1
          0,1 0,2
          ...##..
          S......
          o.....#
          ......#
          .......
          ..###..
        3 Outer parent=- child=- next=- prev=2
          3,0 4,0
          ...So..
          #......
          #.....#
          ......#
          .......
          ..###..
        ",
    );
    check(
        EDGES,
        External,
        Simple,
        "
        0 Outer parent=- child=- next=1 prev=-
          2,5 4,5
          ...##..
          #......
          #.....#
          ......#
          .......
          ..S#o..
        1 Outer parent=- child=- next=2 prev=0
          6,2 6,3
          ...##..
          #......
          #.....S
          ......o
          .......
          ..###..
        2 Outer parent=- child=- next=3 prev=1
          0,1 0,2
          ...##..
          S......
          o.....#
          ......#
          .......
          ..###..
        3 Outer parent=- child=- next=- prev=2
          3,0 4,0
          ...So..
          #......
          #.....#
          ......#
          .......
          ..###..
        ",
    );
    // A blob filling the whole image touches all four edges.
    check(
        "
        ##
        ##
        ",
        Tree,
        All,
        "
        0 Outer parent=- child=- next=- prev=-
          0,0 0,1 1,1 1,0
          So
          oo
        ",
    );
}

#[test]
fn empty_mask_has_no_contours() {
    let mask = Array2::from_elem((3, 4), false);
    for mode in [External, List, CComp, Tree] {
        assert!(find_contours(mask.view(), mode, All).is_empty());
    }
    let empty = Array2::from_elem((0, 0), false);
    assert!(find_contours(empty.view(), Tree, All).is_empty());
}

#[test]
fn trace_outer_border_validates_its_start() {
    use rocktrack_contour::{ContourError, PixelPoint, trace_outer_border};
    let mask = mask_from_ascii(
        "
        .##.
        ###.
        ....
        ",
    );
    let p = PixelPoint::new;
    let traced = trace_outer_border(mask.view(), p(1, 0), All).unwrap();
    assert_eq!(traced, [p(1, 0), p(0, 1), p(1, 1), p(2, 1), p(2, 0)]);
    assert_eq!(
        trace_outer_border(mask.view(), p(4, 0), All),
        Err(ContourError::StartOutOfBounds {
            x: 4,
            y: 0,
            width: 4,
            height: 3
        })
    );
    assert_eq!(
        trace_outer_border(mask.view(), p(-1, 0), All),
        Err(ContourError::StartOutOfBounds {
            x: -1,
            y: 0,
            width: 4,
            height: 3
        })
    );
    assert_eq!(
        trace_outer_border(mask.view(), p(0, 0), All),
        Err(ContourError::StartIsBackground { x: 0, y: 0 })
    );
    assert_eq!(
        trace_outer_border(mask.view(), p(0, 1), All),
        Err(ContourError::StartNotFirstPixel {
            x: 0,
            y: 1,
            nx: 1,
            ny: 0
        })
    );
}
