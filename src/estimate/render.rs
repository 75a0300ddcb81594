//! Pictures of what the algorithm sees, for the CLI and the page: the reference edges placed on the test edges
//! by a candidate pose.

use crate::image::RgbaImage;
use crate::search::Candidate;
use crate::segment::Silhouette;

/// The test edge map in white and the reference edge map, moved by `candidate` (rotation about the reference
/// centroid, scale, shift), in orange, on black; where both meet the pixel is cyan. Same frame as the test.
pub fn overlay(reference: &Silhouette, test: &Silhouette, candidate: &Candidate) -> RgbaImage {
    let (w, h) = (test.width(), test.height());
    let mut data = vec![0u8; w * h * 4];
    for px in data.chunks_exact_mut(4) {
        px[3] = 255;
    }
    let test_edges = test.edge_map();
    for (x, y) in test_edges.points() {
        data[4 * (y * w + x)..4 * (y * w + x) + 3].copy_from_slice(&[255, 255, 255]);
    }
    let pose = crate::geometry::Pose {
        angle_deg: candidate.angle_deg,
        scale: candidate.scale,
        shift: candidate.shift,
    };
    let pivot = reference.centroid();
    // Forward-map each reference edge pixel, sampling it at quarter-pixel steps so large scales leave no gaps.
    for (x, y) in reference.edge_map().points() {
        for (dx, dy) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
            let (tx, ty) = pose.apply(pivot, (x as f64 + dx, y as f64 + dy));
            if tx < 0.0 || ty < 0.0 || tx >= w as f64 || ty >= h as f64 {
                continue;
            }
            let i = 4 * (ty as usize * w + tx as usize);
            let colour = if data[i] == 255 && data[i + 1] == 255 && data[i + 2] == 255
                || data[i] == 0 && data[i + 1] == 220
            {
                [0, 220, 255]
            } else {
                [255, 140, 0]
            };
            data[i..i + 3].copy_from_slice(&colour);
        }
    }
    RgbaImage::from_rgba(w as u32, h as u32, data).unwrap_or_else(|_| test.to_rgba())
}
