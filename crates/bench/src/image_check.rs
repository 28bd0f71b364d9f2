//! The paper's image check of verification, by a vision chat model: the backend half of
//! [`oon_nav::ImageCheck`], kept out of `oon-nav` so that the navigation crate builds without
//! an HTTP client.

use oon_core::Commonsense;
use oon_llm::OpenAiBackend;
use oon_nav::{GoalLook, ImageCheck, SeenView};

/// The paper's image check: a vision chat model (GPT-4o there; any OpenAI-compatible
/// server) compares the crop of the object's best view with the goal picture, or with the
/// goal's words when the goal is text. One request per object and visit; no answer (the
/// server failed, or answered nonsense twice) leaves the text check alone.
pub struct LlmImageCheck<'a> {
    backend: &'a OpenAiBackend,
    padding: f32,
    name: String,
}

impl<'a> LlmImageCheck<'a> {
    /// A check asking `backend`, cropping with `crop_padding` (the mapping config's).
    pub fn new(backend: &'a OpenAiBackend, crop_padding: f32) -> Self {
        Self {
            backend,
            padding: crop_padding,
            name: format!("llm-image:{}", backend.name()),
        }
    }
}

impl ImageCheck for LlmImageCheck<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn score_view(&self, goal: &GoalLook, seen: &SeenView<'_>) -> Option<f32> {
        let k = &seen.frame.intrinsics;
        let crop =
            oon_mapping::crop_rgb(k.width, k.height, &seen.frame.rgb, seen.mask, self.padding);
        self.backend
            .compare_images(&goal.description, goal.picture.as_ref(), &crop)
    }
}
