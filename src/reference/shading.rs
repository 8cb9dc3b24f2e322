//! The colours the reference computes where a ray ends: the rasterizer's shading model, term for
//! term (shaders/mesh.frag and shaders/ground.frag), in f64.

use glam::DVec3;
use image::RgbaImage;

use super::geometry::{Instance, ObjectHit};

/// The light of a frame, eye-relative.
#[derive(Clone, Copy, Debug)]
pub struct Light {
    pub position: DVec3,
    /// Le, the emitted radiance scale.
    pub emitted: f64,
    /// La, the ambient scale.
    pub ambient: f64,
}

/// Blinn-Phong with the seed's terms,
/// `La·base + Le·(kd·max(N·L, 0)·base + ks·max(N·H, 0)^s·[N·L > 0])`, two-sided (a back face is
/// shaded with the normal flipped), seen from `toward_viewer` (unit): the eye for a primary ray,
/// the mirror point for a reflected one (which lies on the line to the virtual eye, so this is
/// what the mirrored draw computes).
pub fn shade_object(
    hit: &ObjectHit,
    instance: &Instance,
    light: &Light,
    toward_viewer: DVec3,
) -> DVec3 {
    let n = if hit.front_facing {
        hit.normal
    } else {
        -hit.normal
    };
    let l = (light.position - hit.position).normalize_or_zero();
    let h = (l + toward_viewer).normalize_or_zero();
    let [kd, ks, shininess] = instance.material.to_array();
    let base = instance.base_color;
    let n_dot_l = n.dot(l);
    let diffuse = kd * n_dot_l.max(0.0) * base;
    let specular = if n_dot_l > 0.0 {
        DVec3::splat(ks * n.dot(h).max(0.0).powf(shininess))
    } else {
        DVec3::ZERO
    };
    light.ambient * base + light.emitted * (diffuse + specular)
}

/// The ground texture as the sampler sees it: rows bottom-up (as uploaded), channels in 0..1,
/// bilinear, repeating. The texture's continuous reconstruction is bilinear; the reference's
/// supersampling then area-filters it over each pixel.
pub struct Texture {
    width: usize,
    height: usize,
    texels: Vec<DVec3>,
}

impl Texture {
    pub fn new(image: &RgbaImage) -> Texture {
        let (width, height) = (image.width() as usize, image.height() as usize);
        let mut texels = Vec::with_capacity(width * height);
        for row in (0..height).rev() {
            for column in 0..width {
                let p = image.get_pixel(column as u32, row as u32);
                texels.push(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64) / 255.0);
            }
        }
        Texture {
            width,
            height,
            texels,
        }
    }

    /// The colour at texture coordinates (u, v), v = 0 at the image's bottom row.
    pub fn sample(&self, u: f64, v: f64) -> DVec3 {
        let x = u * self.width as f64 - 0.5;
        let y = v * self.height as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let wrap = |i: f64, n: usize| i.rem_euclid(n as f64) as usize % n;
        let texel =
            |i: f64, j: f64| self.texels[wrap(j, self.height) * self.width + wrap(i, self.width)];
        let bottom = texel(x0, y0) * (1.0 - fx) + texel(x0 + 1.0, y0) * fx;
        let top = texel(x0, y0 + 1.0) * (1.0 - fx) + texel(x0 + 1.0, y0 + 1.0) * fx;
        bottom * (1.0 - fy) + top * fy
    }
}

/// What an 8-bit colour target keeps of a colour: each channel clamped to 0..1 (the rasterizer
/// stores and blends clamped values).
pub fn saturate(c: DVec3) -> DVec3 {
    c.clamp(DVec3::ZERO, DVec3::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    #[test]
    fn bilinear_sampling_hits_texel_centres_and_blends_between_them() {
        // 2×2: top row red, green; bottom row blue, white.
        let mut image = RgbaImage::new(2, 2);
        image.put_pixel(0, 0, Rgba([255, 0, 0, 255]));
        image.put_pixel(1, 0, Rgba([0, 255, 0, 255]));
        image.put_pixel(0, 1, Rgba([0, 0, 255, 255]));
        image.put_pixel(1, 1, Rgba([255, 255, 255, 255]));
        let t = Texture::new(&image);
        // v = 0 is the bottom row: (0.25, 0.25) is the bottom-left texel's centre, blue.
        assert_eq!(t.sample(0.25, 0.25), DVec3::Z);
        assert_eq!(t.sample(0.25, 0.75), DVec3::X);
        // Halfway between the bottom two texels.
        assert!((t.sample(0.5, 0.25) - DVec3::new(0.5, 0.5, 1.0)).length() < 1e-12);
        // Repeat: u = 0 lies halfway between the last and the first column.
        assert!((t.sample(0.0, 0.25) - t.sample(0.5, 0.25)).length() < 1e-12);
    }
}
