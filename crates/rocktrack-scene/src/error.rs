use thiserror::Error;

/// Errors of the scene-mask stage: invalid parameters (at construction) and a static mask
/// whose shape is not the frame's (at analysis).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SceneError {
    /// A parameter outside its documented range.
    #[error("scene parameter {name} = {value} {reason}")]
    InvalidParam {
        /// The parameter's field name in [`crate::SceneParams`].
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// The static camera mask does not have the frame's shape.
    #[error(
        "static mask has shape {mask_height}x{mask_width} (height x width) but the frame is {frame_height}x{frame_width}"
    )]
    MaskShape {
        /// Frame height.
        frame_height: usize,
        /// Frame width.
        frame_width: usize,
        /// Mask height.
        mask_height: usize,
        /// Mask width.
        mask_width: usize,
    },
}
