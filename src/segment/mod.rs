//! Segment: from an image to its object — per-channel gray-level thresholds (paper §III.A), the object found in a
//! real frame ([`locate`]), the cleaned [`Silhouette`] and its [`EdgeMap`] (Fig. 1b), and the distance fields the
//! searches score with.

pub mod field;
pub mod locate;
pub mod object;
pub mod silhouette;
pub mod threshold;

pub use locate::{Location, Roi};
pub use object::{find_object, segment, FoundObject};
pub use silhouette::{EdgeMap, Silhouette};
pub use threshold::Thresholds;
