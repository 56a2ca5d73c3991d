#include "panicle3d/core/yaml_subset.h"

#include <set>

#include <fmt/format.h>

#include "panicle3d/core/error.h"

namespace panicle3d {
namespace {

constexpr int kMaxFlowDepth = 2;  // a matrix map holding its data sequence
constexpr const char* kMatrixTag = "!!opencv-matrix";

bool IsKeyStart(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_'; }
bool IsKeyChar(char c) { return IsKeyStart(c) || (c >= '0' && c <= '9'); }
bool IsPlainChar(char c) { return IsKeyChar(c) || c == '.' || c == '+' || c == '-'; }
// Outside [ ] / { } a plain value runs to the end of the line and may hold what OpenCV
// writes unquoted: spaces, ( ) / ; (e.g. "reason: no 9x6 chessboard found").
bool IsBlockPlainChar(char c) { return IsPlainChar(c) || c == ' ' || c == '(' || c == ')' || c == '/' || c == ';'; }

// One pass over the text with a cursor; every check names the line it is on.
class SubsetChecker {
 public:
  SubsetChecker(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  void Check() {
    bool in_block_map = false, document_marker_seen = false;
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (RestOfLineIsEmpty()) {
        // blank or comment-only: nothing to check
      } else if (c == '%') {
        if (line_ != 1 || text_.compare(pos_, 5, "%YAML") != 0) Fail("only a first-line %YAML directive is allowed");
        pos_ += 5;
        if ((!Eat(':') && !Eat(' ')) || !EatPlainRun()) Fail("write the directive as %YAML:1.0");
      } else if (text_.compare(pos_, 3, "---") == 0) {
        if (document_marker_seen || !keys_.empty()) Fail("'---' may only start the file, before any key");
        document_marker_seen = true;
        pos_ += 3;
        if (!RestOfLineIsEmpty()) Fail("content after '---'; put '---' on a line of its own");
      } else if (c == ' ') {
        if (!in_block_map) Fail("indented line outside a block; start keys in column 1");
        SkipSpaces();
        if (Eat('-')) {  // a block sequence item: alone (a block map follows) or "- value"
          if (!RestOfLineIsEmpty()) {
            if (!Eat(' ')) Fail("put a space after '-'");
            SkipSpaces();
            if (Peek() == '[' || Peek() == '{') {
              ParseFlow(1);
            } else {
              ParseScalar(/*block=*/true);
            }
          }
          FinishLine();
          continue;
        }
        const std::string field = ParseKey("field");
        if (Peek() != ' ' && !AtLineEnd()) Fail(fmt::format("put a space after '{}:'", field));
        SkipSpaces();
        if (RestOfLineIsEmpty()) Fail(fmt::format("'{}' has no value; write it on the same line", field));
        if (Peek() == '[') {
          ParseFlow(1);
        } else {
          ParseScalar(/*block=*/true);
        }
      } else if (IsKeyStart(c)) {
        in_block_map = ParseTopLevelEntry();
      } else {
        Fail(fmt::format("unexpected '{}'; lines start with a key, a comment or indentation", Printable(c)));
      }
      FinishLine();
    }
  }

 private:
  // Returns true when the entry opens a block (an !!opencv-matrix or a key without a value:
  // its fields or "-" items follow, indented).
  bool ParseTopLevelEntry() {
    const std::string key = ParseKey("key");
    if (!keys_.insert(key).second) Fail(fmt::format("key '{}' appears twice; keep one", key));
    if (Peek() != ' ' && !AtLineEnd()) Fail(fmt::format("put a space after '{}:'", key));
    SkipSpaces();
    if (RestOfLineIsEmpty()) return true;  // a block map or sequence follows, indented
    if (text_.compare(pos_, 15, kMatrixTag) == 0) {
      pos_ += 15;
      SkipSpaces();
      if (RestOfLineIsEmpty()) return true;
      if (Peek() != '{') Fail(fmt::format("after {} give {{rows, cols, dt, data}} or indented fields", kMatrixTag));
    }
    if (Peek() == '{' || Peek() == '[') {
      ParseFlow(1);
    } else {
      ParseScalar(/*block=*/true);
    }
    return false;
  }

  std::string ParseKey(const char* what) {
    if (!IsKeyStart(Peek())) Fail(fmt::format("expected a {} name (letters, digits, _)", what));
    const std::size_t start = pos_;
    while (pos_ < text_.size() && IsKeyChar(text_[pos_])) ++pos_;
    std::string key = text_.substr(start, pos_ - start);
    if (!Eat(':')) Fail(fmt::format("expected ':' after '{}'", key));
    return key;
  }

  // `block`: outside a flow collection, where a plain value may hold spaces.
  void ParseScalar(bool block = false) {
    const char c = Peek();
    if (c == '"' || c == '\'') {
      ++pos_;
      while (pos_ < text_.size() && text_[pos_] != c) {
        const unsigned char u = static_cast<unsigned char>(text_[pos_]);
        if (u < 0x20 || u == '\\') Fail("quoted text holds a line break, control character or backslash");
        ++pos_;
      }
      if (!Eat(c)) Fail("unterminated quoted text");
      return;
    }
    // A lone or leading sign that no number follows ("- 1", "-x") is YAML syntax, not a value.
    const char next = pos_ + 1 < text_.size() ? text_[pos_ + 1] : '\0';
    const bool bare_sign = (c == '-' || c == '+') && !((next >= '0' && next <= '9') || next == '.');
    if (bare_sign || !EatPlainRun()) Fail(fmt::format("unexpected '{}' where a value belongs", Printable(c)));
    if (block) {
      while (pos_ < text_.size() && IsBlockPlainChar(text_[pos_])) ++pos_;
    }
  }

  // '[' or '{' at the cursor; may continue over indented lines.
  void ParseFlow(int depth) {
    if (depth > kMaxFlowDepth) Fail("[ ] / { } nested too deep for a camera.yml/rig.yml");
    const char open = text_[pos_++];
    const char close = open == '[' ? ']' : '}';
    SkipFlowSpace();
    if (Eat(close)) return;
    for (;;) {
      if (open == '{') {
        ParseKey("matrix field");
        if (Peek() != ' ') Fail("put a space after ':' inside { }");
        SkipFlowSpace();
      }
      if (Peek() == '[' || Peek() == '{') {
        ParseFlow(depth + 1);
      } else {
        ParseScalar();
      }
      SkipFlowSpace();
      if (Eat(close)) return;
      if (!Eat(',')) Fail(fmt::format("expected ',' or '{}'", close));
      SkipFlowSpace();
    }
  }

  // Spaces, comments and line breaks inside a flow collection; a continued line must be
  // indented (a key in column 1 means the bracket was never closed).
  void SkipFlowSpace() {
    for (;;) {
      SkipSpaces();
      if (Peek() == '#') SkipComment();
      if (Peek() == '\r') ++pos_;
      if (Peek() != '\n') return;
      ++pos_;
      ++line_;
      if (pos_ >= text_.size()) Fail("file ends inside [ ] / { }; close the bracket");
      if (!RestOfLineIsEmpty() && text_[pos_] != ' ') Fail("unclosed [ or { on an earlier line");
    }
  }

  void FinishLine() {
    SkipSpaces();
    if (Peek() == '#') SkipComment();
    if (Peek() == '\r') ++pos_;
    if (pos_ < text_.size() && text_[pos_] != '\n') {
      Fail(fmt::format("unexpected '{}' after the value", Printable(text_[pos_])));
    }
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }

  bool RestOfLineIsEmpty() const {
    std::size_t p = pos_;
    while (p < text_.size() && text_[p] == ' ') ++p;
    if (p < text_.size() && text_[p] == '#') return true;
    if (p < text_.size() && text_[p] == '\r') ++p;
    return p >= text_.size() || text_[p] == '\n';
  }
  bool AtLineEnd() const { return pos_ >= text_.size() || text_[pos_] == '\n' || text_[pos_] == '\r'; }
  void SkipSpaces() {
    while (pos_ < text_.size() && text_[pos_] == ' ') ++pos_;
  }
  void SkipComment() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
  }
  bool EatPlainRun() {
    const std::size_t start = pos_;
    while (pos_ < text_.size() && IsPlainChar(text_[pos_])) ++pos_;
    return pos_ > start;
  }
  bool Eat(char c) {
    if (Peek() != c) return false;
    ++pos_;
    return true;
  }
  char Peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }

  static std::string Printable(char c) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (c == '\t') return "\\t (tab; indent with spaces)";
    if (u < 0x20 || u >= 0x7f) return fmt::format("\\x{:02x}", u);
    return std::string(1, c);
  }

  [[noreturn]] void Fail(const std::string& what) const {
    ThrowInputError("{}: line {}: {}; camera.yml/rig.yml use a small OpenCV YAML subset "
                    "(see docs/formats.md#yaml-subset)",
                    source_, line_, what);
  }

  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
  std::set<std::string> keys_;
};

}  // namespace

void CheckYamlSubset(const std::string& yaml, const std::string& source) { SubsetChecker(yaml, source).Check(); }

}  // namespace panicle3d
