//! Every copy of the reference object in a scene with several objects ([`Reference::find`]).
//!
//! Candidate regions, each searched: the scene's uneven light is flattened and its channels thresholded as for one
//! object ([`crate::segment::locate::regions`]); every region about the reference object's size becomes a square
//! region of interest about it, in which the usual estimate finds and turns the object (its silhouette search and
//! edge-direction polish). A copy is the reference's size (within [`FindOptions::scale_tolerance`]), and its score is
//! the mean of the estimate's fitness and confidence: another tool, a different model, or two tools touching fit
//! the reference's outline and edges worse than a copy does, and fit several turns about as well. Detections closer than a quarter of the
//! object's length to a better one are the same object found twice. The paper's mode searches one object, so
//! there it is one estimate of the whole scene.

use super::{draw_seed, Estimate, Mode, Reference};
use crate::error::{Error, Result};
use crate::image::{check_dimensions, RgbaImage};
use crate::segment::locate::{regions, Location, Roi};
use crate::segment::object::region;
use std::borrow::Borrow;

/// Longest side of the copy of the scene its candidate regions are found in: a tool a quarter of an 853-px frame
/// long stays about 120 px long, and tools a few pixels apart stay apart.
const SCENE_SIZE: usize = 512;
/// A candidate's radius (centre to farthest pixel) may be this many times the scale tolerance smaller or larger
/// than the reference's: a region's radius follows its silhouette, which a chrome end or a shadow changes.
const RADIUS_SLACK: f64 = 1.4;
/// The square searched about a candidate spans this many of its radii, so that the whole object and a margin of
/// bench are in it.
const SQUARE: f64 = 2.5;
/// At most this many candidates a wanted object are searched (best regions first), and never fewer than
/// [`MIN_CANDIDATES`].
const CANDIDATES_PER_OBJECT: usize = 4;
const MIN_CANDIDATES: usize = 24;
/// Population of each candidate's robust search unless the options set one: a copy among other tools in its
/// square has more poses that fit its outline in part (a handle's two ends, a neighbour's edge) than a lone
/// object, and on the shared scenes 128 individuals find half again as many copies as the estimate's 24.
const FIND_POPULATION: usize = 128;

/// What to look for in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct FindOptions {
    /// At most this many detections, best first.
    pub max_objects: usize,
    /// A detection's score (in [0, 1]: [`Detection::score`]) must reach this.
    pub min_score: f64,
    /// A copy's scale may differ from the reference's by at most this factor (≥ 1; 1.12 accepts 0.89–1.12): one
    /// camera at one height, as at an inspection station, sees every copy at the reference's size, and another
    /// size is another model.
    pub scale_tolerance: f64,
    /// Only this part of the scene is looked at.
    pub roi: Option<Roi>,
}

impl Default for FindOptions {
    fn default() -> Self {
        FindOptions {
            max_objects: 20,
            min_score: 0.63,
            scale_tolerance: 1.12,
            roi: None,
        }
    }
}

impl FindOptions {
    /// Checks the values (the region of interest is checked against the scene in [`Reference::find`]).
    pub fn validate(&self) -> Result<()> {
        if !(1..=1000).contains(&self.max_objects) {
            return Err(Error::option(
                "maxObjects",
                format!("must be 1..=1000, got {}", self.max_objects),
            ));
        }
        if !(0.0..=1.0).contains(&self.min_score) {
            return Err(Error::option(
                "minScore",
                format!("must be in [0, 1], got {}", self.min_score),
            ));
        }
        if !(1.0..=100.0).contains(&self.scale_tolerance) {
            return Err(Error::option(
                "scaleTolerance",
                format!("must be in [1, 100], got {}", self.scale_tolerance),
            ));
        }
        Ok(())
    }
}

/// A rectangle turned about its centre: the reference object's box where a copy of it lies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedBox {
    /// Centre (x, y), in scene pixels.
    pub center: (f64, f64),
    /// Width and height before the turn.
    pub size: (f64, f64),
    /// Counter-clockwise turn on screen, degrees.
    pub angle_deg: f64,
}

impl OrientedBox {
    /// The four corners, in order around the box.
    pub fn corners(&self) -> [(f64, f64); 4] {
        let (s, c) = self.angle_deg.to_radians().sin_cos();
        let (hw, hh) = (self.size.0 / 2.0, self.size.1 / 2.0);
        // Counter-clockwise on screen (y down): (u, v) → (u cos + v sin, −u sin + v cos).
        [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
            .map(|(u, v)| (self.center.0 + u * c + v * s, self.center.1 - u * s + v * c))
    }
}

/// One copy of the reference object found in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Detection {
    /// How well and how distinctly it matches the reference, in [0, 1]: the mean of the estimate's fitness and
    /// confidence (a part of another tool fits some turns about as well as its best, a copy one). Detections are
    /// ranked by it.
    pub score: f64,
    /// Its turn from the reference and the rest of its estimate; `location` is where it is in the scene.
    pub estimate: Estimate,
    /// The reference object's box, turned and scaled onto it.
    pub oriented_box: OrientedBox,
}

/// Every copy found in a scene, best first, and the seed their estimates ran with.
#[derive(Clone, Debug, PartialEq)]
pub struct Findings {
    /// Best first.
    pub detections: Vec<Detection>,
    /// The seed every candidate's estimate ran with (given in the options, or drawn once for the scene).
    pub seed: u64,
}

impl<I: Borrow<RgbaImage>> Reference<I> {
    /// Every copy of the reference object in `scene`, best first (module documentation).
    pub fn find(&self, scene: &RgbaImage, find: &FindOptions) -> Result<Findings> {
        find.validate()?;
        check_dimensions(scene.width(), scene.height(), self.options().max_pixels)
            .map_err(|e| e.in_image("scene"))?;
        let seed = match self.options().seed {
            Some(s) => s,
            None => draw_seed()?,
        };
        let (view, offset) = region(scene, find.roi, "roi")?;
        if self.options().mode == Mode::Paper {
            let e = self.estimator_in(scene, find.roi, seed, None)?.finish();
            let d = self.detection(e);
            let detections = (d.score >= find.min_score)
                .then_some(d)
                .into_iter()
                .collect();
            return Ok(Findings { detections, seed });
        }
        let own = self.located().radius;
        let candidates = regions(&view, SCENE_SIZE)
            .into_iter()
            .filter(|(at, _)| {
                let ratio = RADIUS_SLACK * find.scale_tolerance;
                (own / ratio..=own * ratio).contains(&at.radius)
            })
            .take((CANDIDATES_PER_OBJECT * find.max_objects).max(MIN_CANDIDATES));
        let (w, h) = (view.width() as f64, view.height() as f64);
        let mut detections: Vec<Detection> = Vec::new();
        for (at, _) in candidates {
            let side = (SQUARE * at.radius).min(w).min(h).round();
            let x = (at.centroid.0 - side / 2.0).clamp(0.0, w - side);
            let y = (at.centroid.1 - side / 2.0).clamp(0.0, h - side);
            let roi = Roi {
                x: (x + offset.0) as u32,
                y: (y + offset.1) as u32,
                width: side as u32,
                height: side as u32,
            };
            // A square where no object segments is not a copy.
            let Ok(estimator) = self.estimator_in(scene, Some(roi), seed, Some(FIND_POPULATION))
            else {
                continue;
            };
            let e = estimator.finish();
            let scale = (1.0 / find.scale_tolerance..=find.scale_tolerance).contains(&e.scale);
            let d = self.detection(e);
            if scale && d.score >= find.min_score {
                detections.push(d);
            }
        }
        detections.sort_by(|a, b| b.score.total_cmp(&a.score));
        let apart = own / 2.0;
        let mut kept: Vec<Detection> = Vec::new();
        for d in detections {
            let c = d.estimate.location.centroid;
            let near = |k: &Detection| {
                let o = k.estimate.location.centroid;
                (c.0 - o.0).hypot(c.1 - o.1) < apart
            };
            if !kept.iter().any(near) {
                kept.push(d);
            }
            if kept.len() == find.max_objects {
                break;
            }
        }
        Ok(Findings {
            detections: kept,
            seed,
        })
    }

    fn detection(&self, estimate: Estimate) -> Detection {
        let r: Location = estimate.reference_location;
        let (bx, by, bw, bh) = r.bbox;
        // The box centre relative to the reference centroid, turned and scaled onto the copy's centroid.
        let (u, v) = (
            (bx + bw / 2.0 - r.centroid.0) * estimate.scale,
            (by + bh / 2.0 - r.centroid.1) * estimate.scale,
        );
        let (s, c) = estimate.angle_deg.to_radians().sin_cos();
        let t = estimate.location.centroid;
        Detection {
            score: 0.5 * (estimate.fitness + estimate.confidence),
            oriented_box: OrientedBox {
                center: (t.0 + u * c + v * s, t.1 - u * s + v * c),
                size: (bw * estimate.scale, bh * estimate.scale),
                angle_deg: estimate.angle_deg,
            },
            estimate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_oriented_box_turns_counter_clockwise_on_screen() {
        let b = OrientedBox {
            center: (10.0, 10.0),
            size: (4.0, 2.0),
            angle_deg: 90.0,
        };
        // The box's right end (+u) turns to the top of the screen (−y).
        let [_, top_right, bottom_right, _] = b.corners();
        let right_mid = (
            (top_right.0 + bottom_right.0) / 2.0,
            (top_right.1 + bottom_right.1) / 2.0,
        );
        assert!((right_mid.0 - 10.0).abs() < 1e-9 && (right_mid.1 - 8.0).abs() < 1e-9);
    }

    #[test]
    fn options_out_of_range_are_refused() {
        for bad in [
            FindOptions {
                max_objects: 0,
                ..Default::default()
            },
            FindOptions {
                min_score: 1.5,
                ..Default::default()
            },
            FindOptions {
                scale_tolerance: 0.9,
                ..Default::default()
            },
        ] {
            assert_eq!(bad.validate().unwrap_err().code(), "BAD_OPTION");
        }
    }
}
