//! Finding a `<mesh filename>` on disk and reading its vertices (with `mesh-loader`: STL,
//! COLLADA with its unit and node transforms, OBJ).
//!
//! Resolution, first existing file wins:
//! * `package://NAME/REST`: for each package path `P` (in the order given), `P/NAME/REST`, and
//!   `P/REST` when `P` itself is named `NAME`; then, for each directory `A` above the URDF file
//!   (nearest first), `A/REST` when `A` is named `NAME` and `A/NAME/REST` (a catkin or colcon
//!   source tree, or a package's share directory, needs no option);
//! * `file:///abs/path` and absolute paths as they are; relative paths against the URDF's
//!   directory.

use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Where `filename` may be, in the order tried; `Err` for a scheme cubearm cannot read.
pub(crate) fn candidates(
    filename: &str,
    urdf_dir: Option<&Path>,
    package_paths: &[PathBuf],
) -> Result<Vec<PathBuf>, String> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (name, inner) = rest
            .split_once('/')
            .ok_or_else(|| format!("{filename:?}: expected package://PACKAGE/PATH"))?;
        let mut out = Vec::new();
        for p in package_paths {
            out.push(p.join(name).join(inner));
            if p.file_name().is_some_and(|f| f == name) {
                out.push(p.join(inner));
            }
        }
        if let Some(dir) = urdf_dir {
            for a in dir.ancestors() {
                if a.file_name().is_some_and(|f| f == name) {
                    out.push(a.join(inner));
                }
                out.push(a.join(name).join(inner));
            }
        }
        return Ok(out);
    }
    let path = match filename.strip_prefix("file://") {
        Some(p) => p,
        None if filename.contains("://") => {
            return Err(format!(
                "{filename:?}: only package://, file:// and plain paths are read"
            ))
        }
        None => filename,
    };
    let p = Path::new(path);
    if p.is_absolute() {
        return Ok(vec![p.to_path_buf()]);
    }
    match urdf_dir {
        Some(d) => Ok(vec![d.join(p)]),
        None => Err(format!(
            "{filename:?} is relative, and the URDF was given as text: read it from its file, or give an absolute path"
        )),
    }
}

/// The vertices of every mesh in the file, m (before the URDF's `scale`).
pub(crate) fn vertices(path: &Path) -> Result<Vec<Vector3<f64>>, String> {
    let scene = mesh_loader::Loader::default()
        .load(path)
        .map_err(|e| format!("cannot read mesh {}: {e}", path.display()))?;
    let pts: Vec<Vector3<f64>> = scene
        .meshes
        .iter()
        .flat_map(|m| m.vertices.iter())
        .map(|v| Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    if pts.is_empty() {
        return Err(format!("mesh {} has no vertices", path.display()));
    }
    if let Some(v) = pts.iter().find(|v| !v.iter().all(|x| x.is_finite())) {
        return Err(format!(
            "mesh {} has a non-finite vertex {:?}",
            path.display(),
            v.as_slice()
        ));
    }
    Ok(pts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn package_uris_search_the_options_then_the_urdf_ancestors() {
        let dir = Path::new("/ws/src/arm_description/urdf");
        let c = candidates(
            "package://arm_description/meshes/l1.stl",
            Some(dir),
            &[PathBuf::from("/opt/share")],
        )
        .unwrap();
        assert_eq!(c[0], Path::new("/opt/share/arm_description/meshes/l1.stl"));
        assert!(c.contains(&PathBuf::from("/ws/src/arm_description/meshes/l1.stl")));
        let i = c
            .iter()
            .position(|p| p == Path::new("/ws/src/arm_description/meshes/l1.stl"));
        assert!(i.unwrap() > 0);
        assert_eq!(
            candidates("meshes/a.stl", Some(dir), &[]).unwrap(),
            [PathBuf::from("/ws/src/arm_description/urdf/meshes/a.stl")]
        );
        assert_eq!(
            candidates("file:///m/a.dae", None, &[]).unwrap(),
            [PathBuf::from("/m/a.dae")]
        );
        assert!(candidates("http://x/a.stl", Some(dir), &[])
            .unwrap_err()
            .contains("only package://"));
        assert!(candidates("a.stl", None, &[])
            .unwrap_err()
            .contains("relative"));
        assert!(candidates("package://nopath", None, &[])
            .unwrap_err()
            .contains("package://PACKAGE/PATH"));
    }

    #[test]
    fn an_ascii_stl_is_read() {
        let dir = std::env::temp_dir().join(format!("cubearm-mesh-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("tri.stl");
        std::fs::write(
            &f,
            "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.5 0 0\nvertex 0 0.25 0.125\nendloop\nendfacet\nendsolid t\n",
        )
        .unwrap();
        let v = vertices(&f).unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[2], Vector3::new(0.0, 0.25, 0.125));
        assert!(vertices(&dir.join("none.stl"))
            .unwrap_err()
            .contains("cannot read mesh"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
