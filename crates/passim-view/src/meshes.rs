//! Finding the mesh files a URDF's `<visual>` elements name, for the page.
//!
//! A `package://PKG/PATH` file is looked up as `ROOT/PKG/PATH` and `ROOT/PATH` for each
//! mesh path `ROOT` in order (`--mesh-path` of `passim view`, `mesh_paths` in Python); a
//! `file://` or plain path as itself when absolute, else relative to the URDF's folder.
//! STL (binary or ASCII), COLLADA (`.dae`) and Wavefront OBJ are read, by extension, and
//! parsed in the page by three.js's `STLLoader`, `ColladaLoader` and `OBJLoader`; a visual
//! whose mesh is of another format or is not found is left out.

use std::path::{Path, PathBuf};

/// A mesh file format the page can parse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// STL, binary or ASCII.
    Stl,
    /// COLLADA (`.dae`).
    Collada,
    /// Wavefront OBJ.
    Obj,
}

impl MeshFormat {
    /// The format of `filename`, by its extension (any case).
    pub fn of(filename: &str) -> Option<Self> {
        let ext = Path::new(filename).extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "stl" => Some(Self::Stl),
            "dae" => Some(Self::Collada),
            "obj" => Some(Self::Obj),
            _ => None,
        }
    }

    /// Its name in the page's data.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stl => "stl",
            Self::Collada => "dae",
            Self::Obj => "obj",
        }
    }
}

/// The meshes found so far, each file read once.
#[derive(Debug, Default)]
pub struct MeshStore {
    /// The files, in the order first used.
    pub paths: Vec<PathBuf>,
    /// Their bytes.
    pub bytes: Vec<Vec<u8>>,
    /// Their formats.
    pub formats: Vec<MeshFormat>,
    /// How many mesh references were not found or of another format.
    pub missing: usize,
    /// How many mesh references were found.
    pub found: usize,
}

/// Where the file `filename` of a URDF in `urdf_dir` is, if it exists.
pub fn locate(filename: &str, urdf_dir: &Path, roots: &[PathBuf]) -> Option<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let without_package = rest.split_once('/').map(|(_, p)| p);
        return roots
            .iter()
            .flat_map(|root| [Some(root.join(rest)), without_package.map(|p| root.join(p))])
            .flatten()
            .find(|p| p.is_file());
    }
    let path = Path::new(filename.strip_prefix("file://").unwrap_or(filename));
    let path = if path.is_absolute() {
        path.to_path_buf()
    } else {
        urdf_dir.join(path)
    };
    path.is_file().then_some(path)
}

impl MeshStore {
    /// The index of the mesh `filename` (STL, COLLADA or OBJ), reading it the first time;
    /// `None` (and one more missing) when it is not found, of another format, or cannot be
    /// read.
    pub fn get(&mut self, filename: &str, urdf_dir: &Path, roots: &[PathBuf]) -> Option<usize> {
        let format = MeshFormat::of(filename);
        let found = format.and_then(|_| locate(filename, urdf_dir, roots));
        let (Some(path), Some(format)) = (found, format) else {
            self.missing += 1;
            return None;
        };
        if let Some(k) = self.paths.iter().position(|p| *p == path) {
            self.found += 1;
            return Some(k);
        }
        match std::fs::read(&path) {
            Ok(bytes) => {
                self.paths.push(path);
                self.bytes.push(bytes);
                self.formats.push(format);
                self.found += 1;
                Some(self.bytes.len() - 1)
            }
            Err(_) => {
                self.missing += 1;
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_and_relative_paths_are_found_under_their_roots() {
        let dir = std::env::temp_dir().join(format!("passim-view-meshes-{}", std::process::id()));
        let pkg = dir.join("pkgs/my_robot/meshes");
        std::fs::create_dir_all(&pkg).unwrap();
        std::fs::write(pkg.join("a.stl"), b"solid a\nendsolid a\n").unwrap();
        std::fs::write(pkg.join("b.dae"), b"<COLLADA/>").unwrap();
        std::fs::write(pkg.join("c.obj"), b"v 0 0 0\n").unwrap();
        std::fs::write(pkg.join("d.ply"), b"ply\n").unwrap();
        let roots = [dir.join("nowhere"), dir.join("pkgs")];
        assert_eq!(
            locate("package://my_robot/meshes/a.stl", &dir, &roots),
            Some(pkg.join("a.stl"))
        );
        // A root that is the package itself.
        assert_eq!(
            locate("package://my_robot/meshes/a.stl", &dir, &[dir.join("pkgs/my_robot")]),
            Some(pkg.join("a.stl"))
        );
        assert_eq!(locate("pkgs/my_robot/meshes/a.stl", &dir, &[]), Some(pkg.join("a.stl")));
        assert_eq!(locate("package://my_robot/meshes/a.stl", &dir, &[]), None);
        let mut store = MeshStore::default();
        assert_eq!(store.get("package://my_robot/meshes/a.stl", &dir, &roots), Some(0));
        assert_eq!(store.get("pkgs/my_robot/meshes/a.stl", &dir, &roots), Some(0));
        assert_eq!(store.get("package://my_robot/meshes/b.dae", &dir, &roots), Some(1));
        assert_eq!(store.get("package://my_robot/meshes/c.OBJ", &dir, &roots), None);
        assert_eq!(store.get("package://my_robot/meshes/c.obj", &dir, &roots), Some(2));
        assert_eq!(store.get("package://my_robot/meshes/d.ply", &dir, &roots), None);
        assert_eq!(store.formats, [MeshFormat::Stl, MeshFormat::Collada, MeshFormat::Obj]);
        assert_eq!((store.found, store.missing, store.bytes.len()), (4, 2, 3));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
