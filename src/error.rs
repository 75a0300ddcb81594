//! One error type for the whole crate, split by who is at fault.

use std::fmt;

/// Everything that can go wrong. Every variant is the caller's or the input's fault: after validation the
/// algorithms themselves cannot fail.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// The bytes are not a PNG, JPEG, BMP or TIFF image we can decode (or are truncated / corrupt).
    Decode(String),
    /// This build has no image decoder (the module browsers load: they decode images themselves).
    NoDecoder,
    /// The image is larger than the configured pixel limit; refused before any pixel buffer is allocated.
    TooLarge {
        /// Width in pixels as declared by the image header (or given by the caller).
        width: u64,
        /// Height in pixels.
        height: u64,
        /// The limit in pixels that was exceeded.
        limit: u64,
        /// Which image of a pair ("reference", "test"), when the call had two.
        image: Option<&'static str>,
    },
    /// The image is too small to hold an object (either side below the minimum).
    TooSmall {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// The smallest side accepted.
        min_side: u32,
        /// Which image of a pair ("reference", "test"), when the call had two.
        image: Option<&'static str>,
    },
    /// Raw pixel data does not match the stated dimensions.
    BadPixels(String),
    /// Thresholding found no object distinct from the background.
    NoObject(String),
    /// An option is out of range; the message names the field.
    InvalidOption {
        /// The option's name as the caller spells it.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
}

impl Error {
    /// A stable name for the kind of error, for programs to branch on (the message is for people): `DECODE_FAILED`,
    /// `NO_DECODER`, `TOO_LARGE`, `TOO_SMALL`, `BAD_PIXELS`, `NO_OBJECT`, `BAD_OPTION`.
    pub fn code(&self) -> &'static str {
        match self {
            Error::Decode(_) => "DECODE_FAILED",
            Error::NoDecoder => "NO_DECODER",
            Error::TooLarge { .. } => "TOO_LARGE",
            Error::TooSmall { .. } => "TOO_SMALL",
            Error::BadPixels(_) => "BAD_PIXELS",
            Error::NoObject(_) => "NO_OBJECT",
            Error::InvalidOption { .. } => "BAD_OPTION",
        }
    }

    /// The error as seen from a call with two images: says which one (`"reference"`, `"test"`) it is about.
    pub fn in_image(self, which: &'static str) -> Self {
        match self {
            Error::NoObject(m) => Error::NoObject(format!("in the {which} image: {m}")),
            Error::TooLarge {
                width,
                height,
                limit,
                ..
            } => Error::TooLarge {
                width,
                height,
                limit,
                image: Some(which),
            },
            Error::TooSmall {
                width,
                height,
                min_side,
                ..
            } => Error::TooSmall {
                width,
                height,
                min_side,
                image: Some(which),
            },
            other => other,
        }
    }

    /// Shorthand for an [`Error::InvalidOption`].
    pub fn option(field: &'static str, reason: impl Into<String>) -> Self {
        Error::InvalidOption {
            field,
            reason: reason.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Decode(m) => write!(f, "cannot decode image: {m}"),
            Error::NoDecoder => write!(
                f,
                "this build has no image decoder (the browser module): decode the image in the browser \
                 (createImageBitmap, a canvas' getImageData) and pass its RGBA, or use the Node entry"
            ),
            Error::TooLarge {
                width,
                height,
                limit,
                image,
            } => write!(
                f,
                "{} is too large: {width} x {height} = {} pixels exceeds the limit of {limit} pixels",
                subject(*image),
                width.saturating_mul(*height)
            ),
            Error::TooSmall {
                width,
                height,
                min_side,
                image,
            } => write!(
                f,
                "{} is too small: {width} x {height} (each side must be at least {min_side} pixels)",
                subject(*image)
            ),
            Error::BadPixels(m) => write!(f, "invalid pixel data: {m}"),
            Error::NoObject(m) => write!(f, "no object found: {m}"),
            Error::InvalidOption { field, reason } => write!(f, "invalid option `{field}`: {reason}"),
        }
    }
}

/// "image", or "the reference image".
fn subject(image: Option<&str>) -> String {
    match image {
        Some(which) => format!("the {which} image"),
        None => "image".to_owned(),
    }
}

impl std::error::Error for Error {}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;
