#pragma once
// camera.yml and rig.yml are read with OpenCV's FileStorage, whose YAML parser loops
// forever, overflows the stack or throws std:: exceptions on some malformed text (found by
// fuzz/fuzz_*_yml). Rather than chase each case, the text is first checked against the
// small subset those files need, so OpenCV only ever parses text of a known shape:
//
//   [%YAML:1.0]                          directive, first line only
//   [---]                                document marker, alone, before any key
//   key: scalar                          top-level keys start in column 0, each once
//   key: [!!opencv-matrix] {k: v, k: [a, b, ...]}   flow map, may span lines
//   key: !!opencv-matrix                 block map: the following indented lines are
//      rows: 3                           "name: scalar" or "name: [flow sequence]"
//      data: [ 1., 2.,
//          3. ]
//   key:                                 block sequence / map, as OpenCV writes lists
//      -                                 ("-" alone before an item's indented fields,
//         name: scalar                   or "- value")
//
// plus blank lines and # comments. Scalars are runs of [A-Za-z0-9_.+-] (outside [ ] / { }
// also spaces and ( ) / ;, which OpenCV writes unquoted) or "quoted" / 'quoted' text
// without the quote inside; indentation is spaces; flow collections nest at
// most two deep (a map holding a sequence). What the values mean is checked later by the
// readers.
#include <string>

namespace panicle3d {

// Throws InputError "<source>: line N: <what is wrong>; ..." for text outside the subset.
void CheckYamlSubset(const std::string& yaml, const std::string& source);

}  // namespace panicle3d
