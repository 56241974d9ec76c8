//! The page itself: one HTML file holding three.js (as `data:` URLs of an import map),
//! the replay's data (JSON with base64 `Float32Array`s) and the page's script, so that it
//! opens from `file://` with nothing fetched.

use base64::Engine as _;
use serde_json::Value;

use crate::scene::Replay;

/// The page's file name in the study's directory by default.
pub const DEFAULT_NAME: &str = "view.html";

const TEMPLATE: &str = include_str!("page.html");
const SCRIPT: &str = include_str!("page.js");
const THREE_MODULE: &str = include_str!("../assets/three/three.module.js");
const THREE_CORE: &str = include_str!("../assets/three/three.core.js");
const ORBIT_CONTROLS: &str = include_str!("../assets/three/OrbitControls.js");
const STL_LOADER: &str = include_str!("../assets/three/STLLoader.js");
const OBJ_LOADER: &str = include_str!("../assets/three/OBJLoader.js");
const COLLADA_LOADER: &str = include_str!("../assets/three/ColladaLoader.js");
const COLLADA_PARSER: &str = include_str!("../assets/three/collada/ColladaParser.js");
const COLLADA_COMPOSER: &str = include_str!("../assets/three/collada/ColladaComposer.js");
const TGA_LOADER: &str = include_str!("../assets/three/TGALoader.js");

/// A JavaScript module as a `data:` URL.
fn module_url(text: &str) -> String {
    format!(
        "data:text/javascript;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(text)
    )
}

/// JSON that can stand inside a `<script>` element (no `</` to close it early).
fn script_json(value: &Value) -> String {
    value.to_string().replace("</", "<\\/")
}

/// The import map of the vendored three.js modules.
fn import_map() -> String {
    let map = serde_json::json!({
        "imports": {
            "three": module_url(&THREE_MODULE.replace("'./three.core.js'", "'three/core'")),
            "three/core": module_url(THREE_CORE),
            "three/addons/controls/OrbitControls.js": module_url(ORBIT_CONTROLS),
            "three/addons/loaders/STLLoader.js": module_url(STL_LOADER),
            "three/addons/loaders/OBJLoader.js": module_url(OBJ_LOADER),
            // Relative imports cannot be resolved from a `data:` URL: named in full.
            "three/addons/loaders/ColladaLoader.js": module_url(
                &COLLADA_LOADER
                    .replace("'../loaders/TGALoader.js'", "'three/addons/loaders/TGALoader.js'")
                    .replace("'./collada/ColladaParser.js'", "'three/addons/loaders/collada/ColladaParser.js'")
                    .replace("'./collada/ColladaComposer.js'", "'three/addons/loaders/collada/ColladaComposer.js'")
            ),
            "three/addons/loaders/collada/ColladaParser.js": module_url(COLLADA_PARSER),
            "three/addons/loaders/collada/ColladaComposer.js": module_url(
                &COLLADA_COMPOSER.replace("'./ColladaParser.js'", "'three/addons/loaders/collada/ColladaParser.js'")
            ),
            "three/addons/loaders/TGALoader.js": module_url(TGA_LOADER),
        }
    });
    script_json(&map)
}

fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

/// The page of `replay`.
pub fn html(replay: &Replay) -> String {
    TEMPLATE
        .replace("{{TITLE}}", &escape_html(&replay.title))
        .replace("{{IMPORT_MAP}}", &import_map())
        .replace("{{DATA}}", &script_json(&replay.data))
        .replace("{{SCRIPT}}", SCRIPT)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_core_import_is_the_one_rewritten() {
        assert_eq!(THREE_MODULE.matches("'./three.core.js'").count(), 2);
        let rewritten = THREE_MODULE.replace("'./three.core.js'", "'three/core'");
        assert!(!rewritten.contains("./three.core.js"));
        for addon in [ORBIT_CONTROLS, STL_LOADER] {
            assert!(addon.contains("from 'three';"));
            assert!(!addon.contains("from '."));
        }
        assert_eq!(script_json(&serde_json::json!("a</script>b")), "\"a<\\/script>b\"");
    }

    #[test]
    fn no_embedded_module_has_a_relative_import() {
        // A relative specifier cannot be resolved from a `data:` URL: each is named in full.
        let map: Value = serde_json::from_str(&import_map().replace("<\\/", "</")).unwrap();
        let imports = map["imports"].as_object().unwrap();
        assert_eq!(imports.len(), 9);
        for (name, url) in imports {
            let b64 = url
                .as_str()
                .unwrap()
                .strip_prefix("data:text/javascript;base64,")
                .unwrap();
            let text = String::from_utf8(base64::engine::general_purpose::STANDARD.decode(b64).unwrap()).unwrap();
            for quote in ['\'', '"'] {
                assert!(
                    !text.contains(&format!("from {quote}.")),
                    "{name} imports a relative path"
                );
            }
        }
    }
}
