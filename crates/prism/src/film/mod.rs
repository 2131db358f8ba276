//! The film: per-pixel weighted sums of linear sRGB (pbrt-v4 `RGBFilm` with its default
//! "cie1931" sensor: spectral radiance to XYZ by the colour matching functions, then to
//! the output colour space). By default samples never straddle pixels (the filter is
//! importance sampled), so tiles write disjoint pixels; with `splat` (render.rs) a
//! sample adds to every pixel its filter reaches.

pub mod filter;
pub mod spectral;

pub use filter::{Filter, FilterSampler};
pub use spectral::{SpectralBuckets, SpectralFilmSettings};

use crate::spectrum::color::{linear_srgb_to_xyz, sampled_to_linear_srgb};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

/// One pixel's running sums.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pixel {
    pub rgb_sum: [f64; 3],
    pub weight_sum: f64,
    pub samples: u32,
}

impl Pixel {
    /// Adds one sample of spectral radiance `l` with filter weight `w`, clamped so its
    /// largest sensor (XYZ) component is at most `max_component` (pbrt-v4's
    /// maxcomponentvalue; infinity by default).
    #[inline]
    pub fn add(
        &mut self,
        l: SampledSpectrum,
        lambda: &SampledWavelengths,
        w: f32,
        max_component: f32,
    ) {
        let rgb = clamped_rgb(l, lambda, max_component);
        for c in 0..3 {
            self.rgb_sum[c] += (rgb[c] * w) as f64;
        }
        self.weight_sum += w as f64;
        self.samples += 1;
    }

    /// Records a sample that was dropped (non-finite): it counts towards the weight, as
    /// a zero, so dropping does not brighten the pixel.
    #[inline]
    pub fn add_dropped(&mut self, w: f32) {
        self.weight_sum += w as f64;
        self.samples += 1;
    }

    pub fn rgb(&self) -> [f32; 3] {
        if self.weight_sum == 0.0 {
            return [0.0; 3];
        }
        self.rgb_sum.map(|v| (v / self.weight_sum) as f32)
    }
}

/// A sample's linear sRGB, scaled so its largest sensor (XYZ) component is at most
/// `max_component` (pbrt-v4's maxcomponentvalue).
#[inline]
pub fn clamped_rgb(
    l: SampledSpectrum,
    lambda: &SampledWavelengths,
    max_component: f32,
) -> [f32; 3] {
    let mut rgb = sampled_to_linear_srgb(l, lambda);
    if max_component.is_finite() {
        // A uniform scale commutes with the colour-space matrix: scale by XYZ's maximum.
        let xyz = linear_srgb_to_xyz(rgb);
        let m = xyz[0].max(xyz[1]).max(xyz[2]);
        if m > max_component {
            let s = max_component / m;
            rgb = rgb.map(|v| v * s);
        }
    }
    rgb
}

/// The image being rendered.
#[derive(Clone, Debug)]
pub struct Film {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Pixel>,
    /// A spectral film's wavelength buckets (`Film "spectral"`).
    pub spectral: Option<SpectralBuckets>,
}

impl Film {
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![Pixel::default(); (width * height) as usize],
            spectral: None,
        }
    }

    /// A film that also keeps wavelength buckets.
    pub fn with_spectral(width: u32, height: u32, settings: Option<SpectralFilmSettings>) -> Self {
        let mut f = Self::new(width, height);
        f.spectral = settings.map(|s| SpectralBuckets::new(s, (width * height) as usize));
        f
    }

    /// Linear RGB, row-major from the top-left, multiplied by `scale`.
    pub fn to_rgb(&self, scale: f32) -> Vec<[f32; 3]> {
        self.pixels
            .iter()
            .map(|p| p.rgb().map(|v| v * scale))
            .collect()
    }

    pub fn samples_taken(&self) -> u64 {
        self.pixels.iter().map(|p| p.samples as u64).sum()
    }
}
