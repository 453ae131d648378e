#include "glfw_session.h"

#include <GLFW/glfw3.h>

#include <cstdlib>
#include <mutex>

namespace uwbsim::viz {
namespace {

// GLFW reports errors through one process-wide callback; sessions never overlap (see below).
std::mutex g_mu;
std::string g_last_error;
bool g_in_use = false;

void on_glfw_error(int code, const char* what) {
  std::lock_guard<std::mutex> lk(g_mu);
  g_last_error = std::string(what ? what : "unknown GLFW error") + " (GLFW error " + std::to_string(code) + ")";
}

std::string take_error() {
  std::lock_guard<std::mutex> lk(g_mu);
  std::string e = g_last_error;
  g_last_error.clear();
  return e;
}

}  // namespace

std::string no_display_hint() {
  const char* d = std::getenv("DISPLAY");
  std::string s = d && *d ? std::string("cannot use the X display '") + d + "'" : "no X display (DISPLAY is not set)";
  return s;
}

GlfwSession::GlfwSession(int width_px, int height_px, bool visible, const char* title) {
  {
    std::lock_guard<std::mutex> lk(g_mu);
    if (g_in_use) {
      error_ = "another window or screenshot is already open in this process";
      return;
    }
    g_in_use = true;
    owns_slot_ = true;
  }
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) {
    const std::string e = take_error();
    error_ = no_display_hint() + (e.empty() ? "" : ": " + e);
    return;
  }
  initialised_ = true;
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_SAMPLES, 0);  // exact colours: no multisampling
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 2);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 1);
  window_ = glfwCreateWindow(width_px, height_px, title, nullptr, nullptr);
  if (!window_) {
    const std::string e = take_error();
    error_ = "cannot create an OpenGL window" + (e.empty() ? std::string() : ": " + e);
    return;
  }
  glfwMakeContextCurrent(window_);
}

GlfwSession::~GlfwSession() {
  if (window_) glfwDestroyWindow(window_);
  if (initialised_) glfwTerminate();
  if (owns_slot_) {
    std::lock_guard<std::mutex> lk(g_mu);
    g_in_use = false;
  }
}

}  // namespace uwbsim::viz
