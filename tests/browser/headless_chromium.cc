#include "headless_chromium.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <openssl/evp.h>

namespace panicle3d::browser {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

std::vector<unsigned char> DecodeBase64(const std::string& text) {
  std::vector<unsigned char> bytes(3 * (text.size() / 4));
  const int n = EVP_DecodeBlock(bytes.data(), reinterpret_cast<const unsigned char*>(text.data()), int(text.size()));
  if (n < 0) throw BrowserError("the screenshot is not base64");
  std::size_t padding = 0;
  for (std::size_t i = text.size(); i > 0 && text[i - 1] == '='; --i) ++padding;
  bytes.resize(std::size_t(n) - padding);
  return bytes;
}

// The child's end of a pipe at `target` (3: commands to Chromium, 4: its replies).
void MoveTo(int fd, int target) {
  if (fd != target) {
    dup2(fd, target);
    close(fd);
  } else {
    fcntl(fd, F_SETFD, 0);
  }
}

std::string Text(const nlohmann::json& remote_object) {
  if (remote_object.contains("value")) {
    const auto& v = remote_object.at("value");
    return v.is_string() ? v.get<std::string>() : v.dump();
  }
  return remote_object.value("description", remote_object.value("type", std::string("?")));
}

}  // namespace

std::string ChromiumExecutable() {
  const char* configured = std::getenv("PANICLE3D_CHROMIUM");
  const std::string path = configured != nullptr ? configured : "/usr/bin/chromium";
  return access(path.c_str(), X_OK) == 0 ? path : std::string();
}

std::string Unavailable() {
  if (ChromiumExecutable().empty()) {
    return "no Chromium at /usr/bin/chromium (or $PANICLE3D_CHROMIUM): scripts/install-deps.sh installs Debian's "
           "chromium";
  }
  try {
    HeadlessChromium probe(64, 64);
  } catch (const BrowserError& e) {
    return fmt::format("Chromium does not start: {}", e.what());
  }
  return "";
}

HeadlessChromium::HeadlessChromium(int width, int height) {
  const std::string exe = ChromiumExecutable();
  if (exe.empty()) throw BrowserError("no Chromium executable");
  char dir_template[] = "/tmp/panicle3d-chromium-XXXXXX";
  if (mkdtemp(dir_template) == nullptr) throw BrowserError("cannot create a profile folder in /tmp");
  profile_ = dir_template;
  int commands[2], replies[2];
  if (pipe(commands) != 0 || pipe(replies) != 0) throw BrowserError("cannot create pipes");
  // Both ends above 4 first, so that moving them to 3 and 4 cannot overwrite one another.
  const int command_read = fcntl(commands[0], F_DUPFD, 10), reply_write = fcntl(replies[1], F_DUPFD, 10);
  close(commands[0]);
  close(replies[1]);
  const std::vector<std::string> args{exe,
                                      "--headless",
                                      "--no-sandbox",
                                      "--disable-gpu",
                                      "--use-angle=swiftshader",
                                      "--enable-unsafe-swiftshader",
                                      "--remote-debugging-pipe",
                                      "--user-data-dir=" + profile_.string(),
                                      "--no-first-run",
                                      "--no-default-browser-check",
                                      "--disable-extensions",
                                      "--hide-scrollbars",
                                      "--mute-audio",
                                      fmt::format("--window-size={},{}", width, height),
                                      "about:blank"};
  const std::string log = (profile_ / "chromium.log").string();
  pid_ = fork();
  if (pid_ == 0) {
    MoveTo(command_read, 3);
    MoveTo(reply_write, 4);
    const int null_in = open("/dev/null", O_RDONLY), out = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(null_in, 0);
    dup2(out, 1);
    dup2(out, 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  close(command_read);
  close(reply_write);
  to_browser_ = commands[1];
  from_browser_ = replies[0];
  if (pid_ < 0) throw BrowserError("cannot fork");
  const std::string target = Call("Target.createTarget", {{"url", "about:blank"}}, false, 60).at("targetId");
  session_ = Call("Target.attachToTarget", {{"targetId", target}, {"flatten", true}}, false).at("sessionId");
  for (const char* domain : {"Runtime.enable", "Log.enable", "Network.enable", "Page.enable"}) Call(domain);
  Call("Emulation.setDeviceMetricsOverride",
       {{"width", width}, {"height", height}, {"deviceScaleFactor", 1}, {"mobile", false}});
}

HeadlessChromium::~HeadlessChromium() {
  if (to_browser_ >= 0) close(to_browser_);
  if (from_browser_ >= 0) close(from_browser_);
  if (pid_ > 0) {
    kill(pid_, SIGTERM);
    for (int i = 0; i < 50 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    if (waitpid(pid_, nullptr, WNOHANG) == 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  std::error_code ignored;
  if (!profile_.empty()) fs::remove_all(profile_, ignored);
}

nlohmann::json HeadlessChromium::ReadMessage(double timeout_s) {
  const auto start = Clock::now();
  for (;;) {
    const std::size_t end = buffer_.find('\0');
    if (end != std::string::npos) {
      const std::string text = buffer_.substr(0, end);
      buffer_.erase(0, end + 1);
      return nlohmann::json::parse(text);
    }
    const double left = timeout_s - Since(start);
    if (left <= 0) throw BrowserError(fmt::format("no reply from Chromium within {:.0f} s", timeout_s));
    pollfd p{from_browser_, POLLIN, 0};
    if (poll(&p, 1, int(left * 1000) + 1) <= 0) continue;
    char chunk[1 << 16];
    const ssize_t n = read(from_browser_, chunk, sizeof chunk);
    if (n <= 0) {
      std::string tail;
      std::ifstream in(profile_ / "chromium.log");
      for (std::string line; std::getline(in, line);) tail = line;
      throw BrowserError(fmt::format("Chromium closed the pipe (last log line: {})", tail));
    }
    buffer_.append(chunk, std::size_t(n));
  }
}

void HeadlessChromium::Note(const nlohmann::json& event) {
  const std::string method = event.value("method", std::string());
  const nlohmann::json& params = event.contains("params") ? event.at("params") : nlohmann::json::object();
  if (method == "Runtime.consoleAPICalled" && params.value("type", std::string()) == "error") {
    std::string text = "console.error:";
    for (const auto& arg : params.value("args", nlohmann::json::array())) text += " " + Text(arg);
    errors_.push_back(text);
  } else if (method == "Runtime.exceptionThrown") {
    const auto& details = params.at("exceptionDetails");
    errors_.push_back("uncaught: " + (details.contains("exception") ? Text(details.at("exception"))
                                                                    : details.value("text", std::string())));
  } else if (method == "Log.entryAdded" && params.at("entry").value("level", std::string()) == "error") {
    errors_.push_back("log: " + params.at("entry").value("text", std::string()));
  } else if (method == "Network.requestWillBeSent") {
    urls_.push_back(params.at("request").value("url", std::string()));
  } else if (method == "Page.loadEventFired") {
    loaded_ = true;
  }
}

nlohmann::json HeadlessChromium::Call(const std::string& method, const nlohmann::json& params, bool in_page,
                                      double timeout_s) {
  const int id = next_id_++;
  nlohmann::json message = {{"id", id}, {"method", method}, {"params", params}};
  if (in_page) message["sessionId"] = session_;
  const std::string text = message.dump() + '\0';
  if (write(to_browser_, text.data(), text.size()) != ssize_t(text.size())) {
    throw BrowserError("cannot write to Chromium's pipe");
  }
  const auto start = Clock::now();
  for (;;) {
    const nlohmann::json reply = ReadMessage(timeout_s - Since(start));
    if (!reply.contains("id")) {
      Note(reply);
      continue;
    }
    if (reply.at("id") != id) continue;
    if (reply.contains("error")) throw BrowserError(fmt::format("{}: {}", method, reply.at("error").dump()));
    return reply.value("result", nlohmann::json::object());
  }
}

double HeadlessChromium::Open(const std::string& url, const std::string& ready_expression, double timeout_s) {
  const auto start = Clock::now();
  loaded_ = false;
  const nlohmann::json navigated = Call("Page.navigate", {{"url", url}});
  if (navigated.contains("errorText")) {
    throw BrowserError(fmt::format("{}: {}", url, navigated.at("errorText").get<std::string>()));
  }
  while (!loaded_) {
    if (Since(start) > timeout_s) throw BrowserError(fmt::format("{}: no load event within {:.0f} s", url, timeout_s));
    Note(ReadMessage(timeout_s - Since(start)));
  }
  while (Evaluate("Boolean(" + ready_expression + ")") != true) {
    if (Since(start) > timeout_s) {
      throw BrowserError(fmt::format("{}: `{}` not true within {:.0f} s", url, ready_expression, timeout_s));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return Since(start);
}

nlohmann::json HeadlessChromium::Evaluate(const std::string& expression) {
  const nlohmann::json r = Call("Runtime.evaluate", {{"expression", expression}, {"returnByValue", true}});
  if (r.contains("exceptionDetails")) {
    throw BrowserError(fmt::format("`{}` threw: {}", expression, r.at("exceptionDetails").dump()));
  }
  return r.at("result").value("value", nlohmann::json());
}

std::vector<unsigned char> HeadlessChromium::Screenshot(bool full_page) {
  nlohmann::json params = {{"format", "png"}};
  if (full_page) {
    const nlohmann::json size =
        Evaluate("[document.documentElement.scrollWidth, document.documentElement.scrollHeight]");
    params["captureBeyondViewport"] = true;
    params["clip"] = {{"x", 0}, {"y", 0}, {"width", size[0]}, {"height", size[1]}, {"scale", 1}};
  }
  return DecodeBase64(Call("Page.captureScreenshot", params).at("data").get<std::string>());
}

}  // namespace panicle3d::browser
