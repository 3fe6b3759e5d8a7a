// Scene parser: JSON text → validated Scene. Every problem names its key path; unknown keys are errors.
#pragma once

#include <string>
#include <vector>

#include "cleave/result.h"
#include "scene.h"

namespace cleave::run {

// `overrides` are "key.path=JSON value" edits applied before validation, e.g.
// "bodies[0].settings.iterations=29" (how tests alter one setting without copying a scene).
Result<Scene> parseScene(const std::string& text, const std::string& scenePath,
                         const std::vector<std::string>& overrides = {});

// Reads the file (at most 16 MiB) and parses it.
Result<Scene> loadScene(const std::string& scenePath, const std::vector<std::string>& overrides = {});

// The JSON text of a scene that replays a viewer session: `scene`'s file with its overrides applied
// and its files made absolute, `frames` long, with the `added` events merged into its own "events".
// Refuses added rigid bodies other than unrotated spheres (the viewer shoots only those).
Result<std::string> sessionSceneText(const Scene& scene, const std::vector<SceneEvent>& added, int frames);

}  // namespace cleave::run
