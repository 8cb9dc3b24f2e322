//! A scene's objects, shared between the clones of a scene, and the form the renderers keep
//! resident on the GPU, built once per version of the objects.
//!
//! [`Objects`] is a list of [`Object`] behind an `Arc`: cloning a scene (the window does so every
//! frame) copies no object. Every mutable access goes through `DerefMut`, which makes the list
//! the caller's own (copying it if it is shared) and forgets its resident form, so the resident
//! form can never be stale. Frames hold the resident form by `Arc`; a renderer keeps the one it
//! uploaded and uploads again only when a frame brings another (`Arc::ptr_eq`; the strong
//! reference it keeps stops the address from being reused).

use std::sync::{Arc, OnceLock};

use crate::gpu_data::ObjectData;
use crate::object::Object;

/// What a renderer uploads of a scene's objects when they change, and what a frame's plan needs
/// of them without looking at each object.
#[derive(Debug, PartialEq)]
pub struct ResidentObjects {
    /// One per object, in the scene's order.
    pub data: Vec<ObjectData>,
    /// Each object's mesh.
    pub meshes: Arc<[u32]>,
    /// The object indices ordered by mesh (stable), so each mesh's objects are contiguous.
    pub by_mesh: Arc<[u32]>,
    /// The runs of one mesh in `by_mesh`.
    pub runs: Vec<MeshRun>,
}

/// Objects of one mesh: a range of an order of the objects.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshRun {
    pub mesh: u32,
    pub objects: std::ops::Range<u32>,
}

/// The runs of one mesh in `order` (an order by mesh), each object's mesh `meshes[object]`.
pub fn mesh_runs(meshes: &[u32], order: &[u32]) -> Vec<MeshRun> {
    let mut runs: Vec<MeshRun> = Vec::new();
    for (k, &object) in order.iter().enumerate() {
        let mesh = meshes[object as usize];
        match runs.last_mut() {
            Some(run) if run.mesh == mesh => run.objects.end = k as u32 + 1,
            _ => runs.push(MeshRun {
                mesh,
                objects: k as u32..k as u32 + 1,
            }),
        }
    }
    runs
}

impl ResidentObjects {
    pub fn new(objects: &[Object]) -> ResidentObjects {
        let meshes: Arc<[u32]> = objects.iter().map(|o| o.mesh as u32).collect();
        let by_mesh = order_by(&meshes);
        ResidentObjects {
            data: objects.iter().map(ObjectData::new).collect(),
            runs: mesh_runs(&meshes, &by_mesh),
            by_mesh,
            meshes,
        }
    }
}

/// The indices of `meshes` ordered by their mesh, stably.
pub fn order_by(meshes: &[u32]) -> Arc<[u32]> {
    let mut order: Vec<u32> = (0..meshes.len() as u32).collect();
    order.sort_by_key(|&i| meshes[i as usize]);
    order.into()
}

#[derive(Debug, Default)]
struct Shared {
    list: Vec<Object>,
    resident: OnceLock<Arc<ResidentObjects>>,
}

impl Clone for Shared {
    /// A copy about to be changed: its resident form is built again when asked for.
    fn clone(&self) -> Shared {
        Shared {
            list: self.list.clone(),
            resident: OnceLock::new(),
        }
    }
}

/// A scene's objects (see the module's documentation).
#[derive(Clone, Debug, Default)]
pub struct Objects(Arc<Shared>);

impl Objects {
    /// The objects as the GPU keeps them, built on the first call after a change.
    pub fn resident(&self) -> &Arc<ResidentObjects> {
        self.0
            .resident
            .get_or_init(|| Arc::new(ResidentObjects::new(&self.0.list)))
    }
}

impl std::ops::Deref for Objects {
    type Target = Vec<Object>;
    fn deref(&self) -> &Vec<Object> {
        &self.0.list
    }
}

impl std::ops::DerefMut for Objects {
    /// The list to change: the caller's own, its resident form forgotten.
    fn deref_mut(&mut self) -> &mut Vec<Object> {
        let shared = Arc::make_mut(&mut self.0);
        shared.resident = OnceLock::new();
        &mut shared.list
    }
}

impl PartialEq for Objects {
    fn eq(&self, other: &Objects) -> bool {
        Arc::ptr_eq(&self.0, &other.0) || self.0.list == other.0.list
    }
}

impl From<Vec<Object>> for Objects {
    fn from(list: Vec<Object>) -> Objects {
        Objects(Arc::new(Shared {
            list,
            resident: OnceLock::new(),
        }))
    }
}

impl FromIterator<Object> for Objects {
    fn from_iter<I: IntoIterator<Item = Object>>(iter: I) -> Objects {
        Objects::from(iter.into_iter().collect::<Vec<_>>())
    }
}

impl<'a> IntoIterator for &'a Objects {
    type Item = &'a Object;
    type IntoIter = std::slice::Iter<'a, Object>;
    fn into_iter(self) -> Self::IntoIter {
        self.iter()
    }
}

impl<'a> IntoIterator for &'a mut Objects {
    type Item = &'a mut Object;
    type IntoIter = std::slice::IterMut<'a, Object>;
    fn into_iter(self) -> Self::IntoIter {
        self.deref_mut().iter_mut()
    }
}

use std::ops::DerefMut;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_resident_form_until_one_changes() {
        let a: Objects = vec![Object::seed_teapot(); 3].into();
        let mut b = a.clone();
        assert!(Arc::ptr_eq(a.resident(), b.resident()));
        b[1].position.x += 1.0;
        assert!(!Arc::ptr_eq(a.resident(), b.resident()));
        assert_eq!(b.resident().data[1], ObjectData::new(&b[1]));
        assert_ne!(a.resident().data[1], b.resident().data[1]);
    }

    #[test]
    fn a_change_in_place_forgets_the_resident_form() {
        let mut a: Objects = vec![Object::seed_teapot()].into();
        let before = a.resident().clone();
        a[0].mesh = 2;
        assert_eq!(&*a.resident().meshes, &[2]);
        assert_eq!(&*before.meshes, &[0]);
    }

    #[test]
    fn objects_are_ordered_by_mesh_stably_in_runs() {
        let meshes = [2, 0, 2, 1, 0];
        let order = order_by(&meshes);
        assert_eq!(&*order, &[1, 4, 3, 0, 2]);
        let runs: Vec<(u32, std::ops::Range<u32>)> = mesh_runs(&meshes, &order)
            .into_iter()
            .map(|r| (r.mesh, r.objects))
            .collect();
        assert_eq!(runs, [(0, 0..2), (1, 2..3), (2, 3..5)]);
        assert!(mesh_runs(&[], &[]).is_empty());
    }
}
