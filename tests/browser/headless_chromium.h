#pragma once
// A page in a real headless Chromium (Debian's `chromium`), driven over the DevTools
// protocol on fds 3 and 4 (--remote-debugging-pipe): the report tests and bench_report open
// report.html from file://, read what the page says about itself, click, and take
// screenshots. It records every console error, uncaught exception and error log entry,
// and every URL the page requested.
#include <sys/types.h>

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace panicle3d::browser {

// The Chromium binary: $PANICLE3D_CHROMIUM, else /usr/bin/chromium; empty when neither is
// an executable file.
std::string ChromiumExecutable();

// Why no browser can be started here ("" when one can): the reason a browser test names
// when it skips.
std::string Unavailable();

class BrowserError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class HeadlessChromium {
 public:
  // Starts Chromium with a fresh profile and a `width` x `height` page. WebGL runs on
  // SwiftShader (software), so pages with a 3D viewer draw on machines without a GPU.
  // Throws BrowserError when Chromium cannot start.
  explicit HeadlessChromium(int width = 1280, int height = 900);
  ~HeadlessChromium();
  HeadlessChromium(const HeadlessChromium&) = delete;
  HeadlessChromium& operator=(const HeadlessChromium&) = delete;

  // Navigates to `url`, waits for the load event and then until the JavaScript
  // `ready_expression` is true; returns the seconds from navigation to ready. Throws
  // BrowserError after `timeout_s`.
  double Open(const std::string& url, const std::string& ready_expression, double timeout_s = 60);

  // The value of a JavaScript expression (returned by value); BrowserError if it throws.
  nlohmann::json Evaluate(const std::string& expression);

  // PNG bytes of the viewport, or of the whole page with `full_page`.
  std::vector<unsigned char> Screenshot(bool full_page = false);

  const std::vector<std::string>& errors() const { return errors_; }
  const std::vector<std::string>& requested_urls() const { return urls_; }

 private:
  nlohmann::json Call(const std::string& method, const nlohmann::json& params = nlohmann::json::object(),
                      bool in_page = true, double timeout_s = 60);
  nlohmann::json ReadMessage(double timeout_s);
  void Note(const nlohmann::json& event);
  void Launch(const std::string& exe, int width, int height);  // forks and execs Chromium
  void Stop();                                                 // ends the browser and removes its profile

  pid_t pid_ = -1;
  int socket_ = -1;  // our end of the DevTools pipe
  std::string buffer_;
  int next_id_ = 1;
  std::string session_;
  std::filesystem::path profile_;
  bool loaded_ = false;
  std::vector<std::string> errors_, urls_;
};

}  // namespace panicle3d::browser
