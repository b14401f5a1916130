use crate::error::CoreError;
use serde::{Deserialize, Serialize};

/// Index of a material in a [`MaterialTable`]. Particles store one per particle.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize,
)]
#[serde(transparent)]
pub struct MaterialId(pub u16);

impl MaterialId {
    /// The id as an index into the table.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Named materials, indexed by [`MaterialId`] in insertion order.
///
/// Generic over the material description `M` so that this crate need not know about
/// equations of state or strength models: the hydro layer instantiates it with a struct
/// holding `Arc<dyn EquationOfState>` and an optional strength model.
///
/// ```
/// use sph_core::{MaterialId, MaterialTable};
/// let mut t = MaterialTable::new();
/// let air = t.add("air", 1.4).unwrap();
/// let water = t.add("water", 6.2).unwrap();
/// assert_eq!(water, MaterialId(1));
/// assert_eq!(t.by_name("air"), Some(air));
/// assert_eq!(*t.get(water).unwrap(), 6.2);
/// assert!(t.add("air", 1.0).is_err());
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MaterialTable<M> {
    names: Vec<String>,
    materials: Vec<M>,
}

impl<M> Default for MaterialTable<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M> MaterialTable<M> {
    /// An empty table.
    pub fn new() -> Self {
        Self {
            names: Vec::new(),
            materials: Vec::new(),
        }
    }

    /// Add a material under a unique name; returns its id.
    pub fn add(&mut self, name: impl Into<String>, material: M) -> Result<MaterialId, CoreError> {
        let name = name.into();
        if self.names.contains(&name) {
            return Err(CoreError::DuplicateMaterial(name));
        }
        let max = u16::MAX as usize;
        if self.materials.len() >= max {
            return Err(CoreError::TooManyMaterials { max });
        }
        let id = MaterialId(self.materials.len() as u16);
        self.names.push(name);
        self.materials.push(material);
        Ok(id)
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True if the table is empty.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// The material with this id.
    pub fn get(&self, id: MaterialId) -> Result<&M, CoreError> {
        self.materials
            .get(id.index())
            .ok_or(CoreError::UnknownMaterial {
                id: id.0,
                count: self.materials.len(),
            })
    }

    /// The name of the material with this id.
    pub fn name(&self, id: MaterialId) -> Option<&str> {
        self.names.get(id.index()).map(String::as_str)
    }

    /// Look a material up by name.
    pub fn by_name(&self, name: &str) -> Option<MaterialId> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| MaterialId(i as u16))
    }

    /// Iterate over (id, name, material).
    pub fn iter(&self) -> impl Iterator<Item = (MaterialId, &str, &M)> {
        self.names
            .iter()
            .zip(&self.materials)
            .enumerate()
            .map(|(i, (n, m))| (MaterialId(i as u16), n.as_str(), m))
    }

    /// Check that every id in `ids` refers to a material of this table.
    pub fn check_ids(&self, ids: &[MaterialId]) -> Result<(), CoreError> {
        match ids.iter().find(|id| id.index() >= self.materials.len()) {
            Some(id) => Err(CoreError::UnknownMaterial {
                id: id.0,
                count: self.materials.len(),
            }),
            None => Ok(()),
        }
    }
}
