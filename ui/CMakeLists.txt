# Dear ImGui panels (editor issue).
