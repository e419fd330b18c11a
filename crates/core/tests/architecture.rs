//! The shape of the core crate, read from its sources: no module imports another in a circle,
//! and the frame description (the plan, the planner and what they use) imports nothing that
//! makes GPU objects.

use std::collections::BTreeMap;
use std::path::Path;

/// Each module of `src/` (e.g. `plan`, `passes::lit`) and the crate modules its non-test code
/// names through `crate::`.
fn imports() -> BTreeMap<String, Vec<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let mut folders = vec![src.clone()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("src/ is readable") {
            let path = entry.expect("a directory entry").path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    let module_of = |path: &Path| {
        let relative = path.strip_prefix(&src).expect("inside src/").with_extension("");
        let parts: Vec<String> = relative.iter().map(|p| p.to_string_lossy().into_owned()).collect();
        match parts.last().map(String::as_str) {
            Some("mod") => parts[..parts.len() - 1].join("::"),
            _ => parts.join("::"),
        }
    };
    let modules: Vec<String> = files.iter().map(|f| module_of(f)).collect();
    let mut graph = BTreeMap::new();
    for file in &files {
        let text = std::fs::read_to_string(file).expect("a source file");
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        let mut named = Vec::new();
        for (at, _) in code.match_indices("crate::") {
            let path: String =
                code[at + 7..].chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
            // The longest module the path starts with: `crate::passes::shared::X` names `passes::shared`.
            let target =
                modules.iter().filter(|m| path == **m || path.starts_with(&format!("{m}::"))).max_by_key(|m| m.len());
            if let Some(target) = target
                && *target != module_of(file)
                && !named.contains(target)
            {
                named.push(target.clone());
            }
        }
        graph.insert(module_of(file), named);
    }
    graph
}

#[test]
fn no_module_imports_another_in_a_circle() {
    let graph = imports();
    assert!(graph.contains_key("plan") && graph.contains_key("passes::lit"), "{graph:?}");
    // Depth-first search; a module met again while still on the path closes a circle.
    fn visit<'a>(
        module: &'a str,
        graph: &'a BTreeMap<String, Vec<String>>,
        path: &mut Vec<&'a str>,
        done: &mut Vec<&'a str>,
    ) {
        if done.contains(&module) {
            return;
        }
        if let Some(start) = path.iter().position(|m| *m == module) {
            panic!("import circle: {} -> {module}", path[start..].join(" -> "));
        }
        path.push(module);
        for next in graph.get(module).into_iter().flatten() {
            visit(next, graph, path, done);
        }
        path.pop();
        done.push(module);
    }
    let mut done = Vec::new();
    for module in graph.keys() {
        visit(module, &graph, &mut Vec::new(), &mut done);
    }
}

/// The frame description is pure: what `plan` and `planner` import, and all that imports in
/// turn, creates no GPU object.
#[test]
fn the_plan_imports_no_module_that_makes_gpu_objects() {
    let graph = imports();
    let pure = ["plan", "planner", "lit_variant", "settings", "shaders", "wgsl"];
    let mut reached: Vec<&str> = vec!["plan", "planner"];
    let mut next = 0;
    while next < reached.len() {
        for imported in graph.get(reached[next]).into_iter().flatten() {
            if !reached.contains(&imported.as_str()) {
                reached.push(imported);
            }
        }
        next += 1;
    }
    for module in &reached {
        assert!(pure.contains(module), "the plan reaches {module}, which is not pure description: {reached:?}");
    }
    for module in ["renderer", "passes::lit", "mesh_store", "texture_pool"] {
        assert!(graph.contains_key(module), "{module} is missing: {graph:?}");
    }
}
