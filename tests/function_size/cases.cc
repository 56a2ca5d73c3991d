// The layout of these cases is what the scanner is tested on, so clang-format keeps off:
// clang-format off
// Cases for scripts/check-function-size.sh --expect: every function defined here, in
// order, with its length from the first line of its declaration to its closing brace.
// expect: Short 3
// expect: Eighty 80
// expect: EightyOne 81
// expect: Table::Lookup 9
// expect: Widget::Widget 7
// expect: Widget::operator() 3
// expect: Widget::operator== 3
// expect: Widget::operator[] 3
// expect: Widget::operator bool 3
// expect: Widget::operator+= 4
// expect: Kernel 6
// expect: Strings 8
// expect: outer::Inner::Deep::Value 1
// expect: Deep 3
// expect: TrailingReturn 4
// expect: Cleanup 4
#include <string>

namespace cases {

int Short() {
  return 1;
}

int Eighty() {
  int x = 0;
  x += 0;
  x += 1;
  x += 2;
  x += 3;
  x += 4;
  x += 5;
  x += 6;
  x += 7;
  x += 8;
  x += 9;
  x += 10;
  x += 11;
  x += 12;
  x += 13;
  x += 14;
  x += 15;
  x += 16;
  x += 17;
  x += 18;
  x += 19;
  x += 20;
  x += 21;
  x += 22;
  x += 23;
  x += 24;
  x += 25;
  x += 26;
  x += 27;
  x += 28;
  x += 29;
  x += 30;
  x += 31;
  x += 32;
  x += 33;
  x += 34;
  x += 35;
  x += 36;
  x += 37;
  x += 38;
  x += 39;
  x += 40;
  x += 41;
  x += 42;
  x += 43;
  x += 44;
  x += 45;
  x += 46;
  x += 47;
  x += 48;
  x += 49;
  x += 50;
  x += 51;
  x += 52;
  x += 53;
  x += 54;
  x += 55;
  x += 56;
  x += 57;
  x += 58;
  x += 59;
  x += 60;
  x += 61;
  x += 62;
  x += 63;
  x += 64;
  x += 65;
  x += 66;
  x += 67;
  x += 68;
  x += 69;
  x += 70;
  x += 71;
  x += 72;
  x += 73;
  x += 74;
  x += 75;
  x += 76;
}

int EightyOne() {
  int x = 0;
  x += 0;
  x += 1;
  x += 2;
  x += 3;
  x += 4;
  x += 5;
  x += 6;
  x += 7;
  x += 8;
  x += 9;
  x += 10;
  x += 11;
  x += 12;
  x += 13;
  x += 14;
  x += 15;
  x += 16;
  x += 17;
  x += 18;
  x += 19;
  x += 20;
  x += 21;
  x += 22;
  x += 23;
  x += 24;
  x += 25;
  x += 26;
  x += 27;
  x += 28;
  x += 29;
  x += 30;
  x += 31;
  x += 32;
  x += 33;
  x += 34;
  x += 35;
  x += 36;
  x += 37;
  x += 38;
  x += 39;
  x += 40;
  x += 41;
  x += 42;
  x += 43;
  x += 44;
  x += 45;
  x += 46;
  x += 47;
  x += 48;
  x += 49;
  x += 50;
  x += 51;
  x += 52;
  x += 53;
  x += 54;
  x += 55;
  x += 56;
  x += 57;
  x += 58;
  x += 59;
  x += 60;
  x += 61;
  x += 62;
  x += 63;
  x += 64;
  x += 65;
  x += 66;
  x += 67;
  x += 68;
  x += 69;
  x += 70;
  x += 71;
  x += 72;
  x += 73;
  x += 74;
  x += 75;
  x += 76;
  x += 77;
}

// A namespace-scope lambda and a table are initialisers, not functions.
const auto kLambda = [](int a) {
  return a + 1;
};
const int kTable[] = {1, 2, 3};

struct Table {
  int Lookup(int key) const;
  int values[4] = {0, 1, 2, 3};
};

int Table::Lookup(int key) const {
  // Braces in comments { and literals do not count: "}" '{' R"x(})x" 1'000
  const char* text = "}";
  const char brace = '{';
  const char* raw = R"x(}
})x";
  (void)text, (void)brace, (void)raw;
  return values[key % 4] + 1'000;
}

class Widget {
 public:
  Widget(int a, int b)
      : a_{a},
        b_(b),
        c_{a + b} {
    a_ += 1;
    b_ += 1;
  }
  int operator()(int x) const {
    return x * a_;
  }
  bool operator==(const Widget& other) const {
    return a_ == other.a_;
  }
  int operator[](int i) const {
    return i + b_;
  }
  explicit operator bool() const {
    return c_ != 0;
  }
  Widget& operator+=(int a);

 private:
  int a_, b_, c_;
};

Widget& Widget::operator+=(int a) {
  a_ += a;
  return *this;
}

template <typename T>
__attribute__((always_inline)) inline T Kernel(T a,
                                               T b) {
  [[maybe_unused]] const T c = a + b;
  return c;
}

std::string Strings() {
  // A function-local struct and lambda belong to the function.
  struct Local {
    int Get() const { return 1; }
  };
  const auto twice = [](int a) { return 2 * a; };
  return std::to_string(twice(Local().Get()));
}
}  // namespace cases

namespace outer::Inner {
struct Deep {
  static int Value();
};
}  // namespace outer::Inner

int outer::Inner::Deep::Value() { return 2; }

namespace Outer::Inner {
int Deep() {
  return 3;
}
auto TrailingReturn(int a)
    -> int {
  return a;
}
}  // namespace Outer::Inner

#if defined(CASES_CLEANUP)
extern "C" {
void Cleanup(void) {
  int x = 0;
  (void)x;
}
}
#endif
