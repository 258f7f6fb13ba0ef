//! Unit tests of the plots: ticks, slices, rasterization, rectangles, clipping, and pictures.

use super::*;

#[test]
fn merged_rectangles_cover_the_raster() {
    let (w, h) = (7, 5);
    let raster: Vec<u16> = (0..w * h)
        .map(|k| ((k % w) / 3 + (k / w) / 2) as u16 % 3)
        .collect();
    let mut back = vec![u16::MAX; w * h];
    for (c, (xa, xb), (ya, yb)) in merge_rects(&raster, w, h) {
        for y in ya..yb {
            for x in xa..xb {
                assert_eq!(back[y * w + x], u16::MAX, "overlap");
                back[y * w + x] = c;
            }
        }
    }
    assert_eq!(back, raster);
}

#[test]
fn ticks_near_the_float_limits_are_the_ends() {
    for (lo, hi) in [
        (0.0, 5e-324),
        (5e-324, 1e-323),
        (0.0, 1e-320),
        (-1e308, 1e308),
        (1e300, 1.0000001e300),
    ] {
        let (t, _) = super::ticks(lo, hi, 5);
        assert!(!t.is_empty() && t.len() <= 51, "{lo} {hi}: {t:?}");
    }
}

#[test]
fn ticks_are_round() {
    let (t, d) = ticks(1.2996, 1.7004, 8);
    assert_eq!(d, 2);
    assert_eq!(tick_label(t[0], d), "1.30");
    let (t, d) = ticks(5.6998, 5.8002, 8);
    assert_eq!(d, 2);
    assert_eq!(tick_label(t[1], d), "5.72");
    let (t, d) = ticks(-6.01, 6.01, 6);
    assert_eq!(d, 0);
    assert_eq!(t.len(), 7);
    assert_eq!(tick_label(t[3], d), "0");
}

#[test]
fn clipping() {
    let r = (0.0, 0.0, 10.0, 10.0);
    assert!(clip((-5.0, -5.0), (-1.0, 20.0), r).is_none());
    let (a, b) = clip((-5.0, 5.0), (15.0, 5.0), r).unwrap();
    assert_eq!((a.0, b.0), (0.0, 10.0));
}
