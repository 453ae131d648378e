// GLFW for one observer: initialised on the observer's own GL thread and used only
// there (X11 allows any thread as long as it is always the same one; see docs/live_view.md).
#pragma once
#include <string>

struct GLFWwindow;

namespace uwbsim::viz {

/// Initialises GLFW and creates a window (hidden for screenshots). Never throws: on failure
/// window() is null and error() says why (no display, no GLX, ...).
class GlfwSession {
 public:
  GlfwSession(int width_px, int height_px, bool visible, const char* title);
  ~GlfwSession();
  GlfwSession(const GlfwSession&) = delete;
  GlfwSession& operator=(const GlfwSession&) = delete;
  GLFWwindow* window() const { return window_; }
  const std::string& error() const { return error_; }

 private:
  bool owns_slot_ = false;
  bool initialised_ = false;
  GLFWwindow* window_ = nullptr;
  std::string error_;
};

/// The message for a missing display, naming what to do instead.
std::string no_display_hint();

}  // namespace uwbsim::viz
