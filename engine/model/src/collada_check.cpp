#include "safeprio/engine/model/collada_check.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

namespace safeprio::engine {
namespace {

// Counts saturate: a declared size past 2^64 is as wrong as one past the data.
using Count = std::uint64_t;
constexpr Count kSaturated = std::numeric_limits<Count>::max();
constexpr std::size_t kMostDepth = 1024;
Count add(Count a, Count b) { return a > kSaturated - b ? kSaturated : a + b; }
Count mul(Count a, Count b) { return a != 0 && b > kSaturated / a ? kSaturated : a * b; }

// XML's four white-space characters (assimp also skips form feeds, which XML
// does not allow in text).
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

std::string shown(char c) {
  if (std::isprint(static_cast<unsigned char>(c))) return std::string("'") + c + "'";
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "byte 0x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
  return buffer;
}

enum class Kind { other, triangles, lines, polylist, other_primitive, weights, array, list, accessor };

/// A whitespace-separated list: its values and the sum of the first
/// `summed` of them (the ones assimp reads as counts).
struct List {
  bool present = false;
  std::size_t pos = 0;
  Count values = 0;
  Count sum = 0;
};

// The records of open elements form stacks, as the elements do: what the
// check keeps is bounded by the nesting depth, not by the file's size.
struct Primitive {
  Count count = 0;
  Count offsets = 1;  // index values per vertex: the largest <input> offset + 1
  List vcount;
  std::string element;
  std::size_t pos = 0;
  Kind kind = Kind::other;
};

struct Weights {
  Count count = 0;
  List vcount;
  List v;
};

struct Array {
  std::string element;
  std::size_t pos = 0;
  Count count = 0;
};

struct Accessor {
  std::size_t pos = 0;
  std::string source;
  Count count = 0, stride = 1, offset = 0, params = 0;
};

struct Open {
  std::string name;
  std::size_t pos = 0;
  Kind kind = Kind::other;
  std::size_t record = 0;     // index into the checker's stack of records of this kind
  Kind owner = Kind::other;   // lists: the primitive or weights element they belong to
  std::size_t owner_record = 0;
  bool counted = false;       // content is a list whose values are counted
  bool integers = false;      // ... and must be non-negative integers
  Count summed = 0;           // how many leading values add to the sum
  bool in_value = false;
  Count value = 0;
  List list;
  std::string id;             // arrays
  Count count = 0;            // arrays
};

using Attributes = std::vector<std::pair<std::string, std::string>>;

class Checker {
 public:
  Checker(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  void run() {
    std::size_t i = 0;
    while (i < text_.size()) {
      const std::size_t lt = text_.find('<', i);
      content(i, lt == std::string_view::npos ? text_.size() : lt);
      if (lt == std::string_view::npos) break;
      if (starts(lt, "<!--")) {
        i = past(lt, "-->", "comment");
      } else if (starts(lt, "<![CDATA[")) {
        const std::size_t end = past(lt, "]]>", "CDATA section");
        content(lt + 9, end - 3);
        i = end;
      } else if (starts(lt, "<?")) {
        i = past(lt, "?>", "processing instruction");
      } else if (starts(lt, "<!")) {
        i = declaration(lt);
      } else if (starts(lt, "</")) {
        i = close_tag(lt);
      } else {
        i = open_tag(lt);
      }
    }
    // An unclosed element is pugixml's to refuse (assimp then reads nothing).
    for (const Accessor& a : later_accessors_) check_accessor(a);
  }

 private:
  [[noreturn]] void fail(std::size_t pos, const std::string& what) const {
    throw std::invalid_argument("mesh file '" + name_ + "' line " + std::to_string(line(pos)) + ": " + what);
  }

  std::size_t line(std::size_t pos) const {
    const std::size_t end = std::min(pos, text_.size());
    return 1 + static_cast<std::size_t>(std::count(text_.begin(), text_.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
  }

  bool starts(std::size_t pos, std::string_view prefix) const { return text_.substr(pos, prefix.size()) == prefix; }

  std::size_t past(std::size_t pos, std::string_view end, const char* what) const {
    const std::size_t at = text_.find(end, pos);
    if (at == std::string_view::npos) fail(pos, std::string("unterminated ") + what);
    return at + end.size();
  }

  // <!DOCTYPE ...>, with an internal subset in brackets.
  std::size_t declaration(std::size_t lt) const {
    const std::size_t bracket = text_.find('[', lt), gt = text_.find('>', lt);
    if (gt == std::string_view::npos) fail(lt, "unterminated declaration");
    if (bracket != std::string_view::npos && bracket < gt) return past(bracket, "]>", "declaration");
    return gt + 1;
  }

  void content(std::size_t begin, std::size_t end) {
    if (stack_.empty() || !stack_.back().counted) return;
    Open& top = stack_.back();
    for (std::size_t k = begin; k < end; ++k) {
      const char c = text_[k];
      if (is_space(c)) {
        end_value(top);
        continue;
      }
      if (top.integers && (c < '0' || c > '9'))
        fail(k, "<" + top.name + "> of " + owner_text(top, k) +
                    " must hold whitespace-separated non-negative integers; found " + shown(c));
      if (!top.in_value) {
        top.in_value = true;
        top.value = 0;
        ++top.list.values;
      }
      if (top.integers) top.value = add(mul(top.value, 10), static_cast<Count>(c - '0'));
    }
    end_value(top);
  }

  static void end_value(Open& o) {
    if (!o.in_value) return;
    if (o.list.values <= o.summed) o.list.sum = add(o.list.sum, o.value);
    o.in_value = false;
  }

  // " (line n)" for an element at `pos` when the message's line is another.
  std::string other_line(std::size_t pos, std::size_t message_pos) const {
    const std::size_t n = line(pos);
    return n == line(message_pos) ? "" : " (line " + std::to_string(n) + ")";
  }

  std::string owner_text(const Open& list, std::size_t message_pos) const {
    const Open* owner = nullptr;
    for (auto it = stack_.rbegin(); it != stack_.rend() && owner == nullptr; ++it)
      if (it->kind == list.owner && it->record == list.owner_record) owner = &*it;
    return owner == nullptr ? "its element" : "<" + owner->name + ">" + other_line(owner->pos, message_pos);
  }

  static bool is_name_char(char c) { return !is_space(c) && c != '/' && c != '>' && c != '=' && c != '<' && c != '\0'; }

  std::size_t open_tag(std::size_t lt) {
    std::size_t k = lt + 1;
    while (k < text_.size() && is_name_char(text_[k])) ++k;
    if (k == lt + 1) fail(lt, "malformed tag (a '<' not followed by an element name)");
    Open o;
    o.name = std::string(text_.substr(lt + 1, k - lt - 1));
    o.pos = lt;
    Attributes attributes;
    bool self_closing = false;
    for (;;) {
      while (k < text_.size() && is_space(text_[k])) ++k;
      if (k >= text_.size()) fail(lt, "unterminated tag <" + o.name);
      if (text_[k] == '>') {
        ++k;
        break;
      }
      if (starts(k, "/>")) {
        self_closing = true;
        k += 2;
        break;
      }
      const std::size_t name_begin = k;
      while (k < text_.size() && is_name_char(text_[k])) ++k;
      if (k == name_begin) fail(lt, "malformed tag <" + o.name + ">");
      std::string key(text_.substr(name_begin, k - name_begin));
      while (k < text_.size() && is_space(text_[k])) ++k;
      if (k >= text_.size() || text_[k] != '=') fail(lt, "<" + o.name + ">: attribute '" + key + "' has no value");
      ++k;
      while (k < text_.size() && is_space(text_[k])) ++k;
      if (k >= text_.size() || (text_[k] != '"' && text_[k] != '\''))
        fail(lt, "<" + o.name + ">: the value of attribute '" + key + "' is not quoted");
      const std::size_t close = text_.find(text_[k], k + 1);
      if (close == std::string_view::npos) fail(lt, "<" + o.name + ">: unterminated value of attribute '" + key + "'");
      attributes.emplace_back(std::move(key), std::string(text_.substr(k + 1, close - k - 1)));
      k = close + 1;
    }
    // Deeper than any mesh file nests; assimp reads scene nodes recursively.
    if (stack_.size() >= kMostDepth) fail(lt, "<" + o.name + "> is nested deeper than " + std::to_string(kMostDepth) + " elements");
    classify(o, attributes);
    stack_.push_back(std::move(o));
    if (self_closing) close_element();
    return k;
  }

  std::size_t close_tag(std::size_t lt) {
    const std::size_t gt = text_.find('>', lt);
    if (gt == std::string_view::npos) fail(lt, "unterminated closing tag");
    std::string_view name = text_.substr(lt + 2, gt - lt - 2);
    while (!name.empty() && is_space(name.back())) name.remove_suffix(1);
    if (stack_.empty()) fail(lt, "</" + std::string(name) + "> closes no element");
    if (name != stack_.back().name)
      fail(lt, "</" + std::string(name) + "> does not close <" + stack_.back().name + ">" +
                   other_line(stack_.back().pos, lt));
    close_element();
    return gt + 1;
  }

  static const std::string* attribute(const Attributes& attributes, std::string_view key) {
    for (const auto& [k, v] : attributes)
      if (k == key) return &v;
    return nullptr;
  }

  // A size attribute: absent means `absent`, as in assimp.
  Count number(const Open& o, const Attributes& attributes, std::string_view key, Count absent) const {
    const std::string* value = attribute(attributes, key);
    if (value == nullptr) return absent;
    std::string_view v = *value;
    while (!v.empty() && is_space(v.front())) v.remove_prefix(1);
    while (!v.empty() && is_space(v.back())) v.remove_suffix(1);
    const bool digits = !v.empty() && std::all_of(v.begin(), v.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits)
      fail(o.pos, "<" + o.name + " " + std::string(key) + "=\"" + *value + "\">: " + std::string(key) +
                      " must be a non-negative decimal integer");
    Count n = 0;
    for (const char c : v) n = add(mul(n, 10), static_cast<Count>(c - '0'));
    return n;
  }

  // The innermost open primitive or <vertex_weights> element.
  const Open* owner() const {
    for (auto it = stack_.rbegin(); it != stack_.rend(); ++it) {
      if (it->kind == Kind::triangles || it->kind == Kind::lines || it->kind == Kind::polylist ||
          it->kind == Kind::other_primitive || it->kind == Kind::weights)
        return &*it;
    }
    return nullptr;
  }

  void classify(Open& o, const Attributes& attributes) {
    const std::string& n = o.name;
    const Open* parent = owner();
    if (n == "triangles" || n == "lines" || n == "polylist" || n == "linestrips" || n == "polygons" ||
        n == "trifans" || n == "tristrips") {
      o.kind = n == "triangles" ? Kind::triangles
               : n == "lines"   ? Kind::lines
               : n == "polylist" ? Kind::polylist
                                 : Kind::other_primitive;
      o.record = primitives_.size();
      primitives_.push_back(Primitive{number(o, attributes, "count", 0), 1, {}, n, o.pos, o.kind});
    } else if (n == "vertex_weights") {
      o.kind = Kind::weights;
      o.record = weights_.size();
      weights_.push_back(Weights{number(o, attributes, "count", 0), {}, {}});
    } else if (n == "float_array" || n == "IDREF_array" || n == "Name_array") {
      o.kind = Kind::array;
      o.counted = true;
      o.count = number(o, attributes, "count", 0);
      if (const std::string* id = attribute(attributes, "id")) o.id = *id;
    } else if (n == "accessor") {
      o.kind = Kind::accessor;
      o.record = accessors_.size();
      Accessor a;
      a.pos = o.pos;
      if (const std::string* source = attribute(attributes, "source")) a.source = *source;
      a.count = number(o, attributes, "count", 0);
      a.stride = number(o, attributes, "stride", 1);
      a.offset = number(o, attributes, "offset", 0);
      accessors_.push_back(std::move(a));
    } else if (n == "param") {
      for (auto it = stack_.rbegin(); it != stack_.rend(); ++it) {
        if (it->kind == Kind::accessor) {
          ++accessors_[it->record].params;
          break;
        }
      }
    } else if (parent != nullptr && parent->kind != Kind::weights && n == "input") {
      Primitive& p = primitives_[parent->record];
      p.offsets = std::max(p.offsets, add(number(o, attributes, "offset", 0), 1));
    } else if (parent != nullptr && ((parent->kind != Kind::weights && (n == "p" || n == "h" || n == "vcount")) ||
                                     (parent->kind == Kind::weights && (n == "vcount" || n == "v")))) {
      o.kind = Kind::list;
      o.counted = o.integers = true;
      o.owner = parent->kind;
      o.owner_record = parent->record;
      o.list.present = true;
      o.list.pos = o.pos;
      // assimp sums only the vertex counts of the declared primitives / vertices.
      o.summed = n == "vcount" ? (parent->kind == Kind::weights ? weights_[parent->record].count
                                                                : primitives_[parent->record].count)
                               : 0;
    }
  }

  void close_element() {
    Open o = std::move(stack_.back());
    stack_.pop_back();
    end_value(o);
    switch (o.kind) {
      case Kind::list:
        if (o.owner == Kind::weights) {
          Weights& w = weights_[o.owner_record];
          (o.name == "vcount" ? w.vcount : w.v) = o.list;
        } else if (o.name == "p") {
          check_p(primitives_[o.owner_record], o.list);
        } else if (o.name == "vcount") {
          primitives_[o.owner_record].vcount = o.list;
          check_vcount_entries(primitives_[o.owner_record], o.list.pos);
        }
        break;
      case Kind::array:
        if (o.count > o.list.values)
          fail(o.pos, declared(o.name, o.id, o.count) + " declares " + std::to_string(o.count) +
                          " values but holds " + std::to_string(o.list.values));
        arrays_[o.id] = Array{o.name, o.pos, o.count};
        break;
      case Kind::triangles:
      case Kind::lines:
      case Kind::polylist:
      case Kind::other_primitive:
        primitives_.pop_back();
        break;
      case Kind::weights:
        check_weights(o, weights_.back());
        weights_.pop_back();
        break;
      case Kind::accessor: {
        // Its array comes first in every exporter's output; a later one is checked at the end.
        Accessor& a = accessors_.back();
        if (!a.source.empty() && arrays_.count(a.source.substr(1)) != 0)
          check_accessor(a);
        else
          later_accessors_.push_back(std::move(a));
        accessors_.pop_back();
        break;
      }
      default:
        break;
    }
  }

  static std::string declared(const std::string& element, const std::string& id, Count count) {
    return "<" + element + (id.empty() ? "" : " id=\"" + id + "\"") + " count=\"" + std::to_string(count) + "\">";
  }

  // What assimp reserves before reading a <p> (with the <input>s and the
  // <vcount> read so far, as assimp reads them in document order):
  // 3 × count × offsets indices for <triangles>, 2 × count × offsets for
  // <lines>, the <vcount> sum × offsets for <polylist>; and count entries
  // of <vcount>.
  void check_p(const Primitive& p, const List& list) const {
    if (p.count == 0 || p.kind == Kind::other_primitive) return;  // no size from `count`
    check_vcount_entries(p, list.pos);
    Count need = 0;
    std::string what;
    if (p.kind == Kind::triangles) {
      need = mul(mul(3, p.count), p.offsets);
      what = std::to_string(p.count) + " triangles × 3 vertices";
    } else if (p.kind == Kind::lines) {
      need = mul(p.count, p.offsets);
      what = std::to_string(p.count) + " lines × at least 1 vertex";
    } else {
      need = mul(p.vcount.sum, p.offsets);
      what = "the " + std::to_string(p.vcount.sum) + " vertices its <vcount> counts";
    }
    if (need > list.values)
      fail(list.pos, "<p> of " + declared(p.element, "", p.count) + other_line(p.pos, list.pos) + " holds " +
                         std::to_string(list.values) + " indices; " + what + " × " + std::to_string(p.offsets) +
                         (p.offsets == 1 ? " index offset need " : " index offsets need ") +
                         (need == kSaturated ? "more than 2^64" : std::to_string(need)));
  }

  void check_vcount_entries(const Primitive& p, std::size_t pos) const {
    if (p.kind != Kind::polylist || p.count == 0 || p.vcount.values >= p.count) return;
    fail(pos, declared(p.element, "", p.count) + other_line(p.pos, pos) + " declares " + std::to_string(p.count) +
                  " polygons but its <vcount> holds " + std::to_string(p.vcount.values) + " vertex counts");
  }

  // assimp sizes the per-vertex weight counts from `count` and the weights
  // from the <vcount> sum.
  void check_weights(const Open& o, const Weights& w) const {
    if (w.count == 0) return;
    const std::string element = declared(o.name, "", w.count);
    if (w.vcount.values < w.count)
      fail(w.vcount.present ? w.vcount.pos : o.pos,
           element + " declares " + std::to_string(w.count) + " vertices but its <vcount> holds " +
               std::to_string(w.vcount.values) + " weight counts");
    const Count need = mul(2, w.vcount.sum);
    if (need > w.v.values)
      fail(w.v.present ? w.v.pos : o.pos,
           "<v> of " + element + other_line(o.pos, w.v.present ? w.v.pos : o.pos) + " holds " + std::to_string(w.v.values) + " indices; the " +
               std::to_string(w.vcount.sum) + " weights its <vcount> counts need " +
               (need == kSaturated ? "more than 2^64" : std::to_string(need)) + " (joint, weight) indices");
  }

  // An accessor reads `count` elements of `params` values each, `stride`
  // values apart from `offset`: the last one must lie inside its array.
  void check_accessor(const Accessor& a) const {
    if (a.count == 0 || a.source.empty() || a.source.front() != '#') return;
    const auto array = arrays_.find(a.source.substr(1));
    if (array == arrays_.end()) return;  // an unresolved source is assimp's error
    const Count end = add(add(a.offset, mul(a.count - 1, a.stride)), std::max<Count>(a.params, 1));
    if (end > array->second.count)
      fail(a.pos, "<accessor source=\"" + a.source + "\" count=\"" + std::to_string(a.count) + "\" stride=\"" +
                      std::to_string(a.stride) + "\" offset=\"" + std::to_string(a.offset) + "\"> reads " +
                      (end == kSaturated ? "more than 2^64" : std::to_string(end)) + " values but <" +
                      array->second.element + " id=\"" + array->first + "\">" + other_line(array->second.pos, a.pos) +
                      " declares " + std::to_string(array->second.count));
  }

  std::string_view text_;
  const std::string& name_;
  std::vector<Open> stack_;
  std::vector<Primitive> primitives_;
  std::vector<Weights> weights_;
  std::vector<Accessor> accessors_;        // open ones
  std::vector<Accessor> later_accessors_;  // closed before their array
  std::map<std::string, Array> arrays_;
};

}  // namespace

bool looks_like_collada(const std::string& path, std::string_view head) {
  std::string extension;
  if (const std::size_t dot = path.rfind('.'); dot != std::string::npos && path.find('/', dot) == std::string::npos)
    extension = path.substr(dot);
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".dae" || extension == ".zae") return true;  // .zae: zipped COLLADA
  std::string lower(head);
  std::transform(lower.begin(), lower.end(), lower.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return lower.find("<collada") != std::string::npos;
}

void check_collada_sizes(std::string_view text, const std::string& name) {
  // assimp (5.2) hands COLLADA text to its XML parser as UTF-8 only.
  if (text.substr(0, 2) == "\xff\xfe" || text.substr(0, 2) == "\xfe\xff")
    throw std::invalid_argument("mesh file '" + name + "' is UTF-16 (or UTF-32) encoded; COLLADA meshes are read as UTF-8");
  Checker(text, name).run();
}

}  // namespace safeprio::engine
