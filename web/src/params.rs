//! What the page draws: the URL's parameters (`?scene=…&stage=…`), which a change of scene,
//! sample count or method reloads with, and the live controls, read when one of them moves.

use planar_reflector::frame::FrameState;
use planar_reflector::orbit::Orbit;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::scene::{Scene, Stage};
use web_sys::{Document, HtmlInputElement, HtmlSelectElement, UrlSearchParams};

/// Decided when the page loads.
#[derive(Clone, Debug)]
pub struct Params {
    pub scene: String,
    pub samples: u32,
    pub method: ReflectionMethod,
    /// A still frame at this time (the tests' frames); the animation otherwise.
    pub time: Option<f32>,
    /// Write the first frame into the page as a PNG (`#frame`) for the tests.
    pub capture: bool,
    /// Time this many frames of the animation and write their times into `#bench`.
    pub bench: Option<usize>,
}

fn parsed<T: std::str::FromStr>(query: &UrlSearchParams, key: &str) -> Result<Option<T>, String> {
    match query.get(key) {
        None => Ok(None),
        Some(text) => text
            .parse()
            .map(Some)
            .map_err(|_| format!("?{key}={text}: not a valid value")),
    }
}

impl Params {
    pub fn from_query(search: &str) -> Result<Params, String> {
        let query = UrlSearchParams::new_with_str(search).map_err(|_| "unreadable URL query")?;
        let samples = parsed(&query, "msaa")?.unwrap_or(4);
        if samples != 1 && samples != 4 {
            return Err(format!("?msaa={samples}: WebGPU offers 1 or 4"));
        }
        let method = match query.get("method").as_deref() {
            None | Some("stencil") => ReflectionMethod::Stencil,
            Some("texture") => ReflectionMethod::Texture,
            Some(other) => return Err(format!("?method={other}: stencil or texture")),
        };
        Ok(Params {
            scene: query.get("scene").unwrap_or_else(|| "seed".into()),
            samples,
            method,
            time: parsed(&query, "t")?,
            capture: query.get("capture").is_some(),
            bench: match parsed(&query, "bench")? {
                Some(0) => return Err("?bench=0: time at least one frame".into()),
                n => n,
            },
        })
    }
}

/// The live controls' values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Controls {
    pub stage: Stage,
    pub depth: u32,
    pub alpha: f32,
    pub emitted: f32,
    pub ambient: f32,
    pub kd: f32,
    pub ks: f32,
    pub shininess: f32,
    pub fresnel: bool,
    pub roughness: f32,
    pub jump: bool,
}

fn input(document: &Document, id: &str) -> Option<HtmlInputElement> {
    use wasm_bindgen::JsCast;
    document.get_element_by_id(id)?.dyn_into().ok()
}

fn number(document: &Document, id: &str, fallback: f32) -> f32 {
    input(document, id)
        .and_then(|i| i.value().parse().ok())
        .unwrap_or(fallback)
}

impl Controls {
    /// The scene's own values, the stage and depth from the query (stage 4, depth 1 unless
    /// given), written into the page's controls.
    pub fn initial(scene: &Scene, search: &str, document: &Document) -> Result<Controls, String> {
        let query = UrlSearchParams::new_with_str(search).map_err(|_| "unreadable URL query")?;
        let stage = parsed(&query, "stage")?.unwrap_or(4);
        let stage = Stage::from_number(stage).ok_or(format!("?stage={stage}: 1 to 4"))?;
        let material = scene.objects.first().map(|o| o.material);
        let controls = Controls {
            stage,
            depth: parsed(&query, "depth")?.unwrap_or(1),
            alpha: parsed(&query, "alpha")?.unwrap_or(scene.reflector.alpha),
            emitted: scene.light.emitted,
            ambient: scene.light.ambient,
            kd: material.map_or(1.0, |m| m.kd),
            ks: material.map_or(0.5, |m| m.ks),
            shininess: material.map_or(80.0, |m| m.shininess),
            fresnel: query.get("fresnel").is_some() || scene.reflector.fresnel,
            roughness: parsed(&query, "roughness")?.unwrap_or(scene.reflector.roughness),
            jump: scene.jumping(),
        };
        controls.write(document);
        Ok(controls)
    }

    fn write(&self, document: &Document) {
        use wasm_bindgen::JsCast;
        if let Some(select) = document
            .get_element_by_id("stage")
            .and_then(|e| e.dyn_into::<HtmlSelectElement>().ok())
        {
            select.set_value(&self.stage.number().to_string());
        }
        let values = [
            ("depth", self.depth as f32),
            ("alpha", self.alpha),
            ("le", self.emitted),
            ("la", self.ambient),
            ("kd", self.kd),
            ("ks", self.ks),
            ("shininess", self.shininess),
            ("roughness", self.roughness),
        ];
        for (id, value) in values {
            if let Some(i) = input(document, id) {
                i.set_value(&value.to_string());
            }
        }
        for (id, on) in [("fresnel", self.fresnel), ("jump", self.jump)] {
            if let Some(i) = input(document, id) {
                i.set_checked(on);
            }
        }
    }

    /// The controls as the page shows them now, `self`'s value where one is missing.
    pub fn read(&self, document: &Document) -> Controls {
        use wasm_bindgen::JsCast;
        let stage = document
            .get_element_by_id("stage")
            .and_then(|e| e.dyn_into::<HtmlSelectElement>().ok())
            .and_then(|s| s.value().parse().ok())
            .and_then(Stage::from_number)
            .unwrap_or(self.stage);
        let checked =
            |id, fallback| input(document, id).map_or(fallback, |i: HtmlInputElement| i.checked());
        Controls {
            stage,
            depth: number(document, "depth", self.depth as f32).clamp(1.0, 8.0) as u32,
            alpha: number(document, "alpha", self.alpha),
            emitted: number(document, "le", self.emitted),
            ambient: number(document, "la", self.ambient),
            kd: number(document, "kd", self.kd),
            ks: number(document, "ks", self.ks),
            shininess: number(document, "shininess", self.shininess),
            fresnel: checked("fresnel", self.fresnel),
            roughness: number(document, "roughness", self.roughness),
            jump: checked("jump", self.jump),
        }
    }

    /// `scene` with these values, seen from `orbit` where given: what the frames are drawn
    /// from until a control or the camera moves.
    pub fn view(&self, scene: &Scene, orbit: Option<&Orbit>) -> Scene {
        let mut scene = self.apply(scene);
        if let Some(orbit) = orbit {
            orbit.apply(&mut scene);
        }
        scene
    }

    /// The frame of `viewed` (a [`Controls::view`]) at `time` on a target of `size`.
    pub fn frame(&self, viewed: &Scene, time: f32, (width, height): (u32, u32)) -> FrameState {
        FrameState::new(viewed, self.stage, time, width as f32 / height as f32)
            .with_depth(self.depth)
    }

    /// `scene` with these values: the first mirror's alpha, Fresnel and roughness, the light,
    /// the jumps on or off (off holds each object at its lowest), and, once the material
    /// controls move off the first object's material, every object's (the native panel's rule:
    /// a scene's own materials stand until then).
    pub fn apply(&self, scene: &Scene) -> Scene {
        let mut scene = scene.clone();
        scene.reflector.alpha = self.alpha;
        scene.reflector.fresnel = self.fresnel;
        scene.reflector.roughness = self.roughness;
        scene.light.emitted = self.emitted;
        scene.light.ambient = self.ambient;
        scene.set_jumps(self.jump);
        if let Some(first) = scene.objects.first().map(|o| o.material) {
            let chosen = (self.kd, self.ks, self.shininess);
            if chosen != (first.kd, first.ks, first.shininess) {
                for object in &mut scene.objects {
                    object.material.kd = self.kd;
                    object.material.ks = self.ks;
                    object.material.shininess = self.shininess;
                }
            }
        }
        scene
    }
}
