// The COLLADA size check (collada_check.hpp): every declared size beyond the
// data behind it is refused with the file, the line and the element; what
// assimp reads correctly still passes the check and loads.
#include "safeprio/engine/model/collada_check.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "engine/engine_test_support.hpp"
#include "safeprio/engine/model/mesh.hpp"

namespace safeprio::engine {
namespace {

// A tetrahedron (4 vertices, 4 triangles), one element a line so that line
// numbers can be asserted: line 5 the array, 6 the accessor, 8 the triangles.
const std::string kTetra = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh><source id="p">
    <float_array id="pa" count="12">0 0 0 0.1 0 0 0 0.1 0 0 0 0.1</float_array>
    <technique_common><accessor source="#pa" count="4" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2 0 1 3 0 2 3 1 2 3</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The message of the check's refusal ("" if it passes).
std::string refusal(const std::string& text) {
  try {
    check_collada_sizes(text, "t.dae");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

void expect_refused(const std::string& text, const std::string& line, const std::string& what) {
  const std::string message = refusal(text);
  EXPECT_NE(message.find("mesh file 't.dae' line " + line + ": "), std::string::npos) << message;
  EXPECT_NE(message.find(what), std::string::npos) << "'" << what << "' not in: " << message;
}

TEST(ColladaCheck, ValidFileLoads) {
  EXPECT_EQ(refusal(kTetra), "");
  const MeshVertices mesh = load_mesh(test::write_file("check_tetra.dae", kTetra), Eigen::Vector3d::Ones());
  EXPECT_EQ(mesh.triangles, 4u);
  EXPECT_EQ(convex_hull_vertices(mesh.vertices_m).size(), 4u);  // assimp gives each face corner its own vertex
}

// The fuzz finding (docs/RELIABILITY.md): assimp never consumes the '"' and
// appends index 0 until memory runs out.
TEST(ColladaCheck, StrayCharacterInAnIndexListIsRefused) {
  const std::string stray = replaced(kTetra, "<p>0 1 2 0 1 3", "<p>0 1 2 0\"1 3");
  expect_refused(stray, "8", "<p> of <triangles> must hold whitespace-separated non-negative integers; found '\"'");
  expect_refused(replaced(kTetra, "<p>0 1 2", "<p>0 -1 2"), "8", "found '-'");
  expect_refused(replaced(kTetra, "<p>0 1 2", "<p>0 1.5 2"), "8", "found '.'");
  expect_refused(replaced(kTetra, "<p>0 1 2", "<p>0 1\v2"), "8", "found byte 0x0b");
  // An entity or a CDATA section hides no character from the check.
  expect_refused(replaced(kTetra, "<p>0 1 2", "<p>0 1&#34;2"), "8", "found '&'");
  expect_refused(replaced(kTetra, "<p>0 1 2 0 1 3 0 2 3 1 2 3</p>", "<p><![CDATA[0 1 2 0\"1 3 0 2 3 1 2 3]]></p>"), "8",
                 "found '\"'");
  // Through the loader, before assimp reads anything.
  const std::string path = test::write_file("check_stray.dae", stray);
  try {
    load_mesh(path, Eigen::Vector3d::Ones());
    ADD_FAILURE() << "loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mesh file '" + path + "' line 8: <p>"), std::string::npos) << e.what();
  }
}

// 3 indices per triangle and per index offset; a missing vertex is enough.
TEST(ColladaCheck, TriangleCountBeyondTheIndicesIsRefused) {
  expect_refused(replaced(kTetra, "<triangles count=\"4\">", "<triangles count=\"5\">"), "8",
                 "<p> of <triangles count=\"5\"> holds 12 indices; 5 triangles × 3 vertices × 1 index "
                 "offset need 15");
  // The element's own line when the <p> starts on another.
  expect_refused(replaced(replaced(kTetra, "<triangles count=\"4\">", "<triangles count=\"5\">"), "/><p>", "/>\n<p>"), "9",
                 "<p> of <triangles count=\"5\"> (line 8) holds 12 indices");
  expect_refused(replaced(kTetra, "<triangles count=\"4\">", "<triangles count=\"99999999999999999999999\">"), "8",
                 "need more than 2^64");
  expect_refused(replaced(kTetra, "offset=\"0\"/><p>", "offset=\"1\"/><p>"), "8", "× 2 index offsets need 24");
  expect_refused(replaced(kTetra, "offset=\"0\"/><p>", "offset=\"4000000000\"/><p>"), "8",
                 "× 4000000001 index offsets need 48000000012");
}

TEST(ColladaCheck, SizeAttributesMustBeDecimalIntegers) {
  expect_refused(replaced(kTetra, "<triangles count=\"4\">", "<triangles count=\"-4\">"), "8",
                 "<triangles count=\"-4\">: count must be a non-negative decimal integer");
  expect_refused(replaced(kTetra, "<triangles count=\"4\">", "<triangles count=\"0x4\">"), "8", "decimal integer");
  expect_refused(replaced(kTetra, "stride=\"3\"", "stride=\"three\""), "6", "stride must be");
}

TEST(ColladaCheck, ArrayCountBeyondItsValuesIsRefused) {
  expect_refused(replaced(kTetra, "count=\"12\"", "count=\"1000000000\""), "5",
                 "<float_array id=\"pa\" count=\"1000000000\"> declares 1000000000 values but holds 12");
}

TEST(ColladaCheck, AccessorBeyondItsArrayIsRefused) {
  expect_refused(replaced(kTetra, "count=\"4\" stride=\"3\"", "count=\"5\" stride=\"3\""), "6",
                 "<accessor source=\"#pa\" count=\"5\" stride=\"3\" offset=\"0\"> reads 15 values but <float_array "
                 "id=\"pa\"> (line 5) declares 12");
  expect_refused(replaced(kTetra, "count=\"4\" stride=\"3\"", "count=\"4\" stride=\"3\" offset=\"1\""), "6",
                 "reads 13 values");
  // An accessor before its array is checked at the end.
  const std::string array = "<float_array id=\"pa\" count=\"12\">0 0 0 0.1 0 0 0 0.1 0 0 0 0.1</float_array>";
  expect_refused(replaced(replaced(replaced(kTetra, array, ""), "count=\"4\" stride=\"3\"", "count=\"5\" stride=\"3\""),
                          "</technique_common>", "</technique_common>" + array),
                 "6", "<accessor source=\"#pa\" count=\"5\" stride=\"3\" offset=\"0\"> reads 15 values");
  // Exactly the array: count 4 × stride 3 = 12 values.
  EXPECT_EQ(refusal(replaced(kTetra, "count=\"4\" stride=\"3\"", "count=\"2\" stride=\"3\" offset=\"6\"")), "");
}

const std::string kPolylist =
    "<polylist count=\"2\"><input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/>"
    "<vcount>3 3</vcount><p>0 1 2 0 1 3</p></polylist>";

TEST(ColladaCheck, PolylistSizesAreBoundByItsLists) {
  const std::string polylist = replaced(kTetra, "<triangles count=\"4\"><input semantic=\"VERTEX\" source=\"#v\" "
                                                "offset=\"0\"/><p>0 1 2 0 1 3 0 2 3 1 2 3</p></triangles>",
                                        kPolylist);
  EXPECT_EQ(refusal(polylist), "");
  EXPECT_EQ(load_mesh(test::write_file("check_polylist.dae", polylist), Eigen::Vector3d::Ones()).triangles, 2u);
  expect_refused(replaced(polylist, "<polylist count=\"2\">", "<polylist count=\"3\">"), "8",
                 "<polylist count=\"3\"> declares 3 polygons but its <vcount> holds 2 vertex counts");
  expect_refused(replaced(polylist, "<vcount>3 3</vcount>", ""), "8", "its <vcount> holds 0 vertex counts");
  expect_refused(replaced(polylist, "<vcount>3 3</vcount>", "<vcount>3 3000000000</vcount>"), "8",
                 "holds 6 indices; the 3000000003 vertices its <vcount> counts × 1 index offset need 3000000003");
  expect_refused(replaced(polylist, "<vcount>3 3</vcount>", "<vcount>3 3x</vcount>"), "8",
                 "<vcount> of <polylist> must hold whitespace-separated non-negative integers; found 'x'");
  // assimp reads only the first `count` vertex counts.
  EXPECT_EQ(refusal(replaced(polylist, "<vcount>3 3</vcount>", "<vcount>3 3 99</vcount>")), "");
}

TEST(ColladaCheck, VertexWeightSizesAreBoundByItsLists) {
  const std::string skin = replaced(
      kTetra, "<library_visual_scenes>",
      "<library_controllers><controller id=\"c\"><skin source=\"#g\"><vertex_weights count=\"2\">"
      "<vcount>1 2</vcount><v>0 0 0 1 1 2</v></vertex_weights></skin></controller></library_controllers>\n"
      "  <library_visual_scenes>");
  EXPECT_EQ(refusal(skin), "");
  expect_refused(replaced(skin, "<vertex_weights count=\"2\">", "<vertex_weights count=\"2000000000\">"), "10",
                 "<vertex_weights count=\"2000000000\"> declares 2000000000 vertices but its <vcount> holds 2");
  expect_refused(replaced(skin, "<vcount>1 2</vcount>", "<vcount>1 4000000000</vcount>"), "10",
                 "<v> of <vertex_weights count=\"2\"> holds 6 indices; the 4000000001 weights its <vcount> counts "
                 "need 8000000002");
}

// What assimp reads as a well-formed index list passes: comments and CDATA
// around the numbers, line breaks, more offsets, generous <lines> counts.
TEST(ColladaCheck, WellFormedVariantsPassAndLoad) {
  const std::string variants[] = {
      replaced(kTetra, "<p>0 1 2 0 1 3 0 2 3 1 2 3</p>", "<p><![CDATA[0 1 2 0 1 3 0 2 3 1 2 3]]></p>"),
      replaced(kTetra, "<p>0 1 2 0 1 3 0 2 3 1 2 3</p>", "<p>\r\n\t0 1 2\n0 1 3\n0 2 3\n1 2 3\n</p><!-- 4 faces -->"),
      replaced(kTetra, "<triangles count=\"4\">", "<!-- <p>\"</p> --><triangles count=\"4\">"),
      replaced(kTetra, "offset=\"0\"/><p>0 1 2 0 1 3 0 2 3 1 2 3",
               "offset=\"0\"/><input semantic=\"NORMAL\" source=\"#p\" offset=\"1\"/>"
               "<p>0 0 1 1 2 2 0 0 1 1 3 3 0 0 2 2 3 3 1 1 2 2 3 3"),
  };
  int n = 0;
  for (const std::string& text : variants) {
    EXPECT_EQ(refusal(text), "") << text;
    const MeshVertices mesh =
        load_mesh(test::write_file("check_variant" + std::to_string(n++) + ".dae", text), Eigen::Vector3d::Ones());
    EXPECT_EQ(mesh.triangles, 4u) << text;
  }
  // assimp tolerates a wrong <lines> count (SketchUp writes one): up to one line per index passes.
  const std::string lines = "<lines count=\"6\"><input semantic=\"VERTEX\" source=\"#v\" offset=\"0\"/><p>0 1 1 2 2 3</p></lines>";
  EXPECT_EQ(refusal(replaced(kTetra, "</mesh>", lines + "</mesh>")), "");
  expect_refused(replaced(kTetra, "</mesh>", replaced(lines, "count=\"6\"", "count=\"7\"") + "</mesh>"), "9",
                 "<p> of <lines count=\"7\"> holds 6 indices; 7 lines × at least 1 vertex × 1 index offset need 7");
}

TEST(ColladaCheck, MalformedTagsAreRefused) {
  expect_refused(replaced(kTetra, "</triangles>", "</triangle>"), "8", "</triangle> does not close <triangles>");
  expect_refused(replaced(kTetra, "count=\"4\">", "count=4>"), "8", "the value of attribute 'count' is not quoted");
}

// kTetra's <instance_geometry> is 5 elements deep; `extra` nodes around its <node>.
std::string nested(int extra) {
  std::string open, close;
  for (int i = 0; i < extra; ++i) {
    open += "<node>";
    close += "</node>";
  }
  return replaced(replaced(kTetra, "<node id=\"n\">", open + "<node id=\"n\">"), "</node>", "</node>" + close);
}

TEST(ColladaCheck, NestingIsBounded) {
  EXPECT_EQ(refusal(nested(1019)), "");  // 1024 levels
  expect_refused(nested(1020), "10", "<instance_geometry> is nested deeper than 1024 elements");
}

TEST(ColladaCheck, RecognisesColladaByNameOrRoot) {
  EXPECT_TRUE(looks_like_collada("a/b.dae", ""));
  EXPECT_TRUE(looks_like_collada("a/B.DAE", ""));
  EXPECT_TRUE(looks_like_collada("a/b.zae", ""));
  EXPECT_TRUE(looks_like_collada("a/b.xml", kTetra.substr(0, 200)));
  EXPECT_FALSE(looks_like_collada("a/b.stl", "solid x\n"));
  EXPECT_FALSE(looks_like_collada("a.dae/b.obj", "v 0 0 0\n"));
}

// assimp unpacks a zip archive named .dae itself, past the check: refused.
TEST(ColladaCheck, ZippedColladaIsRefused) {
  const std::string path = test::write_file("check_zipped.dae", std::string("PK\x03\x04", 4) + std::string(60, '\0'));
  try {
    load_mesh(path, Eigen::Vector3d::Ones());
    ADD_FAILURE() << "loaded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mesh file '" + path + "' is a zip archive"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace safeprio::engine
