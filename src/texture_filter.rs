//! How the ground's texture is filtered, and the mip chain both backends upload for it.
//!
//! - `bilinear`: one level, linear between texels: the seed's look (WebGPU's default texture has
//!   one mip level). Far and grazing parts of the ground alias: many texels fall in a pixel and
//!   four of them are read.
//! - `trilinear`: a mip chain, each level a 2 × 2 box filter of the one above, read linearly
//!   within and between the two levels nearest the pixel's footprint.
//! - `anisotropic`: trilinear, with up to [`MAX_ANISOTROPY`] samples along the footprint's long
//!   axis, so a grazing view is filtered along its length without blurring across it.
//!
//! The chain is made on the CPU, once, in the texture's stored values (the texture is sampled as
//! `UNORM`, so the shader's own filtering happens in those values too), and the same bytes go to
//! Vulkan and wgpu, so the backends differ only in what their samplers do.

use image::RgbaImage;

use crate::{Error, Result};

/// The largest anisotropy asked for (the common hardware limit), clamped to the device's.
pub const MAX_ANISOTROPY: f32 = 16.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TextureFilter {
    Bilinear,
    Trilinear,
    Anisotropic,
}

impl TextureFilter {
    pub const ALL: [TextureFilter; 3] = [
        TextureFilter::Bilinear,
        TextureFilter::Trilinear,
        TextureFilter::Anisotropic,
    ];

    pub fn name(self) -> &'static str {
        match self {
            TextureFilter::Bilinear => "bilinear",
            TextureFilter::Trilinear => "trilinear",
            TextureFilter::Anisotropic => "anisotropic",
        }
    }

    /// Whether the texture needs its mip chain.
    pub fn mipmapped(self) -> bool {
        self != TextureFilter::Bilinear
    }

    /// The filter a device uses for `requested`: the one asked for, or (`None`) the best it has,
    /// anisotropic where it samples anisotropically, else trilinear. Asking for anisotropic
    /// filtering on a device without it is refused, not quietly downgraded.
    pub fn resolve(requested: Option<TextureFilter>, anisotropy: bool) -> Result<TextureFilter> {
        match requested {
            Some(TextureFilter::Anisotropic) if !anisotropy => Err(Error::Unsupported(
                "--texture-filter anisotropic: this device does not filter anisotropically (no samplerAnisotropy); use trilinear".into(),
            )),
            Some(filter) => Ok(filter),
            None if anisotropy => Ok(TextureFilter::Anisotropic),
            None => Ok(TextureFilter::Trilinear),
        }
    }
}

/// `texture`'s levels down to 1 × 1 (only `texture` itself unless `mipmapped`), each a 2 × 2
/// box filter of the level above, rounded to nearest. A level's side is half the one above,
/// rounded down, so an odd side's last row or column is left out of the level below (a side of 1
/// stays 1, its texel counted twice). The project's textures are powers of two, where this never
/// happens.
pub fn mip_chain(texture: &RgbaImage, mipmapped: bool) -> Vec<RgbaImage> {
    let mut levels = vec![texture.clone()];
    if !mipmapped {
        return levels;
    }
    loop {
        let above = levels.last().expect("level 0");
        let (w, h) = above.dimensions();
        if w == 1 && h == 1 {
            return levels;
        }
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let level = RgbaImage::from_fn(nw, nh, |x, y| {
            let mut sum = [0u32; 4];
            for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let p = above.get_pixel((2 * x + dx).min(w - 1), (2 * y + dy).min(h - 1));
                for (s, &c) in sum.iter_mut().zip(&p.0) {
                    *s += c as u32;
                }
            }
            image::Rgba(sum.map(|s| ((s + 2) / 4) as u8))
        });
        levels.push(level);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_halves_down_to_one_texel_and_averages_boxes() {
        let texture = RgbaImage::from_fn(8, 4, |x, y| {
            image::Rgba([(x * 30) as u8, (y * 60) as u8, 7, 255])
        });
        let chain = mip_chain(&texture, true);
        let sizes: Vec<(u32, u32)> = chain.iter().map(|l| l.dimensions()).collect();
        assert_eq!(sizes, [(8, 4), (4, 2), (2, 1), (1, 1)]);
        // Level 1, texel (1, 0): texels x 2..3, y 0..1 of level 0.
        let p = chain[1].get_pixel(1, 0).0;
        assert_eq!(p, [75, 30, 7, 255]);
        assert_eq!(mip_chain(&texture, false).len(), 1);
    }

    #[test]
    fn odd_sides_round_down_and_leave_their_last_texel_out() {
        let texture = RgbaImage::from_fn(3, 1, |x, _| image::Rgba([(x * 100) as u8, 0, 0, 255]));
        let chain = mip_chain(&texture, true);
        assert_eq!(chain[1].dimensions(), (1, 1));
        // Texels 0 and 1, the one row counted twice: (0 + 100 + 0 + 100) / 4; texel 2 is left out.
        assert_eq!(chain[1].get_pixel(0, 0).0[0], 50);
    }

    #[test]
    fn the_default_is_the_best_the_device_has_and_anisotropy_is_never_faked() {
        assert_eq!(
            TextureFilter::resolve(None, true).unwrap(),
            TextureFilter::Anisotropic
        );
        assert_eq!(
            TextureFilter::resolve(None, false).unwrap(),
            TextureFilter::Trilinear
        );
        assert!(TextureFilter::resolve(Some(TextureFilter::Anisotropic), false).is_err());
        assert_eq!(
            TextureFilter::resolve(Some(TextureFilter::Bilinear), true).unwrap(),
            TextureFilter::Bilinear
        );
    }
}
