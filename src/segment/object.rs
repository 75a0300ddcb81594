//! One image's object, found and segmented: the image (or its region of interest) located ([`super::locate`]),
//! cut about its object when it is small in its frame or found on flattened channels, and thresholded at the
//! working size.

use super::locate::{locate, Framed, Framing, Located, Location, Roi, CROP_SIDE};
use super::{Silhouette, Thresholds};
use crate::error::Result;
use crate::image::{check_dimensions, ColorPlanes, ImageView, RgbaImage, DEFAULT_MAX_PIXELS};

/// An object whose square ([`CROP_SIDE`] × its radius) spans less than this share of its image's longer side is
/// cut out before the working-size resize.
const LARGE_OBJECT: f64 = 0.75;

/// The image, or only its region of interest, and the region's offset.
pub(crate) fn region<'a>(
    image: &'a RgbaImage,
    roi: Option<Roi>,
    field: &'static str,
) -> Result<(ImageView<'a>, (f64, f64))> {
    match roi {
        None => Ok((ImageView::new(image, None), (0.0, 0.0))),
        Some(r) => {
            r.check(image.width(), image.height(), field)?;
            Ok((
                ImageView::new(image, Some(r.rect())),
                (f64::from(r.x), f64::from(r.y)),
            ))
        }
    }
}

/// Whether an object is cut out of its image before the working-size resize: when it was found on flattened
/// channels (a camera frame), or when it is small in its frame.
pub(crate) fn needs_cut(view: &ImageView, at: &Located) -> bool {
    at.background.is_some()
        || CROP_SIDE * at.radius < LARGE_OBJECT * view.width().max(view.height()) as f64
}

/// The silhouette of a whole frame (`planes`, made from `image` unchanged if given) at the working size: the one
/// locating it made when that was at this size already, else a segmentation of its own.
pub(crate) fn whole_frame_silhouette(
    located: Option<Silhouette>,
    planes: &ColorPlanes,
    image: Option<&RgbaImage>,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<Silhouette> {
    match located {
        Some(s) if planes.fits_within(working_size) => Ok(s),
        _ => at_working_size(planes, image, working_size, thresholds),
    }
}

/// The framing of silhouette `s` made from the whole of `planes`, which start at `offset` in the input.
pub(crate) fn whole(planes: &ColorPlanes, s: &Silhouette, offset: (f64, f64)) -> Framing {
    Framing {
        origin: offset,
        step: (
            planes.width as f64 / s.width() as f64,
            planes.height as f64 / s.height() as f64,
        ),
    }
}

/// One image's object, found and segmented as an estimate does it when the other image frames its object the
/// same way ([`crate::Estimator::new`]): what the thresholding step made of the image.
#[derive(Clone, Debug)]
pub struct FoundObject {
    /// The silhouette at the working size.
    pub silhouette: Silhouette,
    /// Where it is in the input image.
    pub location: Location,
    /// What was thresholded, at the silhouette's size: the image, or the square cut about its object.
    pub view: ColorPlanes,
    /// When the object was found on flattened channels: the view's deviations from the background, which the
    /// per-channel levels split.
    pub deviations: Option<ColorPlanes>,
}

/// Finds and segments the object of one image (or of its region of interest) at `working_size` (0: full size).
pub fn find_object(
    image: &RgbaImage,
    roi: Option<Roi>,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<FoundObject> {
    check_dimensions(image.width(), image.height(), DEFAULT_MAX_PIXELS)?;
    let (view, offset) = region(image, roi, "roi")?;
    let mut at = locate(&view, thresholds)?;
    if !needs_cut(&view, &at) {
        let planes = at.planes.take().unwrap_or_else(|| view.to_planes());
        let silhouette = whole_frame_silhouette(
            at.silhouette.take(),
            &planes,
            roi.is_none().then_some(image),
            working_size,
            thresholds,
        );
        // As in an estimate: when the whole frame does not segment at the working size, the square cut about
        // the object still may.
        if let Ok(silhouette) = silhouette {
            let view = planes.resized(silhouette.width(), silhouette.height());
            let location = whole(&planes, &silhouette, offset).locate(&silhouette);
            return Ok(FoundObject {
                silhouette,
                location,
                view,
                deviations: None,
            });
        }
    }
    let framed = Framed::around(&view, &at, offset);
    let n = match working_size {
        0 => framed.side(),
        w => w,
    };
    let (view, deviations) = framed.views(n);
    let silhouette = framed.silhouette_of(&view, deviations.as_ref(), thresholds)?;
    let view = std::sync::Arc::unwrap_or_clone(view);
    Ok(FoundObject {
        location: framed.framing(n).locate(&silhouette),
        silhouette,
        view,
        deviations,
    })
}

/// Segments an RGBA image at the working resolution: resize (area averaging), threshold per channel, clean up.
pub fn segment(
    image: &RgbaImage,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<Silhouette> {
    let planes = ColorPlanes::from_rgba(image);
    at_working_size(&planes, Some(image), working_size, thresholds)
}

/// Segments planes after shrinking them to `working_size` if they are larger (without a copy if they are not).
/// `source` is the image the planes were made from unchanged, if they were: at full size its bytes give the
/// levels and the raw binary image more cheaply.
pub(crate) fn at_working_size(
    planes: &ColorPlanes,
    source: Option<&RgbaImage>,
    working_size: usize,
    thresholds: Thresholds,
) -> Result<Silhouette> {
    if planes.fits_within(working_size) {
        match source {
            Some(image) => Silhouette::from_image_and_planes(image, planes, thresholds),
            None => Silhouette::from_planes(planes, thresholds),
        }
    } else {
        Silhouette::from_planes(&planes.resized_to_fit(working_size), thresholds)
    }
}
