// ROS 2 messages in CDR (XCDR1, little endian): alignment is to the value's
// own size, counted from the end of the 4-byte encapsulation header.
#include <spir/log/ros2.h>

#include <spir/util/utf8.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

namespace spir::ros2 {

static_assert(std::endian::native == std::endian::little, "CDR here is written little-endian");

std::uint64_t Time::nanoseconds() const {
  if (sec < 0) return 0;
  return static_cast<std::uint64_t>(sec) * 1000000000ull + nanosec;
}

Time Time::fromSeconds(double seconds) {
  if (!std::isfinite(seconds) || seconds < std::numeric_limits<std::int32_t>::min() ||
      seconds >= std::numeric_limits<std::int32_t>::max()) {
    throw std::invalid_argument("ros2::Time: " + std::to_string(seconds) + " s does not fit");
  }
  double whole = std::floor(seconds);
  auto nanosec = static_cast<std::int64_t>(std::llround((seconds - whole) * 1e9));
  if (nanosec >= 1000000000) {
    whole += 1.0;
    nanosec -= 1000000000;
  }
  return Time{static_cast<std::int32_t>(whole), static_cast<std::uint32_t>(nanosec)};
}

namespace {

constexpr char kEncapsulation[4] = {0x00, 0x01, 0x00, 0x00};  // CDR_LE, no options

class CdrWriter {
 public:
  CdrWriter() { out_.append(kEncapsulation, 4); }
  std::string take() { return std::move(out_); }
  template <class T>
  void value(T v) {
    align(sizeof(T));
    char raw[sizeof(T)];
    std::memcpy(raw, &v, sizeof(T));
    out_.append(raw, sizeof(T));
  }
  void string(std::string_view s) {
    value(static_cast<std::uint32_t>(s.size() + 1));
    out_.append(s);
    out_.push_back('\0');
  }
  void bytes(std::string_view b) {
    value(static_cast<std::uint32_t>(b.size()));
    out_.append(b);
  }
  template <std::size_t N>
  void doubles(const std::array<double, N>& a) {
    for (double v : a) value(v);
  }
  void time(const Time& t) {
    value(t.sec);
    value(t.nanosec);
  }
  void header(const Header& h) {
    time(h.stamp);
    string(h.frame_id);
  }

 private:
  void align(std::size_t n) {
    while ((out_.size() - 4) % n != 0) out_.push_back('\0');
  }
  std::string out_;
};

class CdrReader {
 public:
  CdrReader(std::string_view cdr, std::string_view type) : data_(cdr), type_(type) {
    if (cdr.size() < 4) fail("message", "shorter than the 4-byte CDR header");
    if (cdr[0] != 0x00 || cdr[1] != 0x01) {
      fail("message",
           "not little-endian plain CDR (encapsulation " + hex(cdr[0]) + hex(cdr[1]) + ")");
    }
    at_ = 4;
  }
  template <class T>
  T value(const char* field) {
    align(sizeof(T), field);
    need(sizeof(T), field);
    T v;
    std::memcpy(&v, data_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  double finite(const char* field) {
    const double v = value<double>(field);
    if (!std::isfinite(v)) fail(field, "not a finite number");
    return v;
  }
  std::string string(const char* field) {
    const auto n = value<std::uint32_t>(field);
    if (n == 0) fail(field, "a string without its terminating NUL");
    need(n, field);
    const std::string_view text = data_.substr(at_, n - 1);
    if (data_[at_ + n - 1] != '\0') fail(field, "a string without its terminating NUL");
    if (!isWellFormedUtf8(text, true)) fail(field, "not well-formed UTF-8");
    at_ += n;
    return std::string(text);
  }
  std::string_view bytes(const char* field) {
    const auto n = value<std::uint32_t>(field);
    need(n, field);
    const std::string_view b = data_.substr(at_, n);
    at_ += n;
    return b;
  }
  template <std::size_t N>
  std::array<double, N> doubles(const char* field) {
    std::array<double, N> a{};
    for (double& v : a) v = finite(field);
    return a;
  }
  std::uint32_t count(const char* field, std::size_t element_bytes, std::size_t max) {
    const auto n = value<std::uint32_t>(field);
    if (n > max || n * element_bytes > data_.size() - at_) {
      fail(field, "a count of " + std::to_string(n) + " that the message cannot hold");
    }
    return n;
  }
  Time time(const char* field) {
    Time t;
    t.sec = value<std::int32_t>(field);
    t.nanosec = value<std::uint32_t>(field);  // out of range: for the reader to refuse
    return t;
  }
  Header header() {
    Header h;
    h.stamp = time("header.stamp");
    h.frame_id = string("header.frame_id");
    return h;
  }
  std::size_t at() const { return at_; }
  void skip(std::size_t n) { at_ += n; }
  [[noreturn]] void fail(const char* field, const std::string& problem) const {
    throw InputError(std::string(type_), 0, field, problem);
  }

 private:
  static std::string hex(char c) {
    static const char* digits = "0123456789abcdef";
    const auto u = static_cast<unsigned char>(c);
    return {digits[u >> 4], digits[u & 15]};
  }
  void align(std::size_t n, const char* field) {
    const std::size_t pad = (n - (at_ - 4) % n) % n;
    need(pad, field);
    at_ += pad;
  }
  void need(std::size_t n, const char* field) const {
    if (n > data_.size() - at_) {
      fail(field, "the message ends " + std::to_string(n - (data_.size() - at_)) +
                      " bytes short of this field");
    }
  }
  std::string_view data_;
  std::string_view type_;
  std::size_t at_ = 0;
};

// The .msg texts, field lines only (their comments left out).
const char* const kTimeMsg = "int32 sec\nuint32 nanosec\n";
const char* const kHeaderMsg = "builtin_interfaces/Time stamp\nstring frame_id\n";
const char* const kPointMsg = "float64 x\nfloat64 y\nfloat64 z\n";
const char* const kQuaternionMsg = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const char* const kVector3Msg = "float64 x\nfloat64 y\nfloat64 z\n";

std::string section(const char* name, const char* text) {
  return std::string(80, '=') + "\nMSG: " + name + "\n" + text;
}

std::map<std::string, std::string, std::less<>> definitions() {
  const std::string header =
      section("std_msgs/Header", kHeaderMsg) + section("builtin_interfaces/Time", kTimeMsg);
  const std::string vector3 = section("geometry_msgs/Vector3", kVector3Msg);
  const std::string quaternion = section("geometry_msgs/Quaternion", kQuaternionMsg);
  const std::string twist =
      section("geometry_msgs/Twist", "Vector3 linear\nVector3 angular\n") + vector3;
  std::map<std::string, std::string, std::less<>> d;
  d[std::string(kOdometry)] =
      "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n"
      "geometry_msgs/TwistWithCovariance twist\n" +
      header + section("geometry_msgs/PoseWithCovariance", "Pose pose\nfloat64[36] covariance\n") +
      section("geometry_msgs/Pose", "Point position\nQuaternion orientation\n") +
      section("geometry_msgs/Point", kPointMsg) + quaternion +
      section("geometry_msgs/TwistWithCovariance", "Twist twist\nfloat64[36] covariance\n") + twist;
  d[std::string(kCompressedImage)] =
      "std_msgs/Header header\nstring format\nuint8[] data\n" + header;
  d[std::string(kFoxgloveCompressedImage)] =
      "builtin_interfaces/Time timestamp\nstring frame_id\nuint8[] data\nstring format\n" +
      section("builtin_interfaces/Time", kTimeMsg);
  d[std::string(kCameraInfo)] =
      "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
      "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
      "uint32 binning_y\nRegionOfInterest roi\n" +
      header +
      section("sensor_msgs/RegionOfInterest",
              "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n");
  d[std::string(kTfMessage)] =
      "geometry_msgs/TransformStamped[] transforms\n" +
      section("geometry_msgs/TransformStamped",
              "std_msgs/Header header\nstring child_frame_id\nTransform transform\n") +
      header + section("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n") +
      vector3 + quaternion;
  d[std::string(kTwist)] = "Vector3 linear\nVector3 angular\n" + vector3;
  d[std::string(kTwistStamped)] = "std_msgs/Header header\nTwist twist\n" + header + twist;
  d[std::string(kString)] = "string data\n";
  return d;
}

}  // namespace

namespace {

// The top-level fields of a ros2msg text: (type without its package, name).
// Throws std::invalid_argument for a line that is not "TYPE NAME [DEFAULT]"
// or "TYPE NAME=VALUE".
std::vector<std::pair<std::string, std::string>> topFields(std::string_view text) {
  std::vector<std::pair<std::string, std::string>> fields;
  std::size_t at = 0;
  int number = 0;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    std::string line(text.substr(at, end - at));
    at = end + 1;
    ++number;
    if (line.rfind("====", 0) == 0) break;  // the first dependency: the top level is done
    if (const std::size_t hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string type, name;
    if (!(words >> type)) continue;  // blank or a comment
    if (!(words >> name)) {
      throw std::invalid_argument("line " + std::to_string(number) + ": '" + type.substr(0, 40) +
                                  "' has no field name");
    }
    if (line.find('=') != std::string::npos) continue;  // a constant: TYPE NAME=VALUE
    if (const std::size_t slash = type.rfind('/'); slash != std::string::npos)
      type = type.substr(slash + 1);
    fields.emplace_back(type, name);
  }
  return fields;
}

}  // namespace

std::string schemaMismatch(std::string_view type, std::string_view schema_text) {
  std::vector<std::pair<std::string, std::string>> theirs, ours;
  try {
    theirs = topFields(schema_text);
  } catch (const std::invalid_argument& e) {
    return std::string("does not parse: ") + e.what();
  }
  ours = topFields(definition(type));
  for (std::size_t i = 0; i < std::max(theirs.size(), ours.size()); ++i) {
    const auto text = [](const std::vector<std::pair<std::string, std::string>>& f, std::size_t k) {
      return k < f.size() ? "'" + f[k].first + " " + f[k].second + "'" : std::string("nothing");
    };
    if (i >= theirs.size() || i >= ours.size() || theirs[i] != ours[i]) {
      return "field " + std::to_string(i + 1) + " is " + text(theirs, i) +
             " where the definition has " + text(ours, i);
    }
  }
  return {};
}

const std::string& definition(std::string_view type) {
  static const auto all = definitions();
  const auto it = all.find(type);
  if (it == all.end())
    throw std::invalid_argument("no ROS 2 definition for '" + std::string(type) + "'");
  return it->second;
}

std::string encode(const Odometry& m) {
  CdrWriter w;
  w.header(m.header);
  w.string(m.child_frame_id);
  w.doubles(m.position);
  w.doubles(m.orientation);
  w.doubles(m.pose_covariance);
  w.doubles(m.linear);
  w.doubles(m.angular);
  w.doubles(m.twist_covariance);
  return w.take();
}

std::string encode(const CompressedImage& m) {
  CdrWriter w;
  w.header(m.header);
  w.string(m.format);
  w.bytes(m.data);
  return w.take();
}

std::string encode(const FoxgloveCompressedImage& m) {
  CdrWriter w;
  w.time(m.timestamp);
  w.string(m.frame_id);
  w.bytes(m.data);
  w.string(m.format);
  return w.take();
}

std::string encode(const CameraInfo& m) {
  CdrWriter w;
  w.header(m.header);
  w.value(m.height);
  w.value(m.width);
  w.string(m.distortion_model);
  w.value(static_cast<std::uint32_t>(m.d.size()));
  for (double v : m.d) w.value(v);
  w.doubles(m.k);
  w.doubles(m.r);
  w.doubles(m.p);
  w.value(m.binning_x);
  w.value(m.binning_y);
  w.value(m.roi_x_offset);
  w.value(m.roi_y_offset);
  w.value(m.roi_height);
  w.value(m.roi_width);
  w.value(static_cast<std::uint8_t>(m.roi_do_rectify ? 1 : 0));
  return w.take();
}

std::string encode(const TfMessage& m) {
  CdrWriter w;
  w.value(static_cast<std::uint32_t>(m.transforms.size()));
  for (const TransformStamped& t : m.transforms) {
    w.header(t.header);
    w.string(t.child_frame_id);
    w.doubles(t.translation);
    w.doubles(t.rotation);
  }
  return w.take();
}

std::string encode(const Twist& m) {
  CdrWriter w;
  w.doubles(m.linear);
  w.doubles(m.angular);
  return w.take();
}

std::string encode(const TwistStamped& m) {
  CdrWriter w;
  w.header(m.header);
  w.doubles(m.twist.linear);
  w.doubles(m.twist.angular);
  return w.take();
}

std::string encode(const String& m) {
  CdrWriter w;
  w.string(m.data);
  return w.take();
}

Odometry decodeOdometry(std::string_view cdr) {
  CdrReader r(cdr, kOdometry);
  Odometry m;
  m.header = r.header();
  m.child_frame_id = r.string("child_frame_id");
  m.position = r.doubles<3>("pose.pose.position");
  m.orientation = r.doubles<4>("pose.pose.orientation");
  m.pose_covariance = r.doubles<36>("pose.covariance");
  m.linear = r.doubles<3>("twist.twist.linear");
  m.angular = r.doubles<3>("twist.twist.angular");
  m.twist_covariance = r.doubles<36>("twist.covariance");
  return m;
}

CompressedImage decodeCompressedImageHeader(std::string_view cdr, std::size_t* data_offset,
                                            std::size_t* data_size) {
  CdrReader r(cdr, kCompressedImage);
  CompressedImage m;
  m.header = r.header();
  m.format = r.string("format");
  const std::string_view data = r.bytes("data");
  if (data_offset != nullptr) *data_offset = static_cast<std::size_t>(data.data() - cdr.data());
  if (data_size != nullptr) *data_size = data.size();
  return m;
}

CompressedImage decodeCompressedImage(std::string_view cdr) {
  std::size_t offset = 0, size = 0;
  CompressedImage m = decodeCompressedImageHeader(cdr, &offset, &size);
  m.data = std::string(cdr.substr(offset, size));
  return m;
}

FoxgloveCompressedImage decodeFoxgloveCompressedImage(std::string_view cdr) {
  CdrReader r(cdr, kFoxgloveCompressedImage);
  FoxgloveCompressedImage m;
  m.timestamp = r.time("timestamp");
  m.frame_id = r.string("frame_id");
  m.data = std::string(r.bytes("data"));
  m.format = r.string("format");
  return m;
}

CameraInfo decodeCameraInfo(std::string_view cdr) {
  CdrReader r(cdr, kCameraInfo);
  CameraInfo m;
  m.header = r.header();
  m.height = r.value<std::uint32_t>("height");
  m.width = r.value<std::uint32_t>("width");
  m.distortion_model = r.string("distortion_model");
  const std::uint32_t n = r.count("d", 8, 64);
  for (std::uint32_t i = 0; i < n; ++i) m.d.push_back(r.finite("d"));
  m.k = r.doubles<9>("k");
  m.r = r.doubles<9>("r");
  m.p = r.doubles<12>("p");
  m.binning_x = r.value<std::uint32_t>("binning_x");
  m.binning_y = r.value<std::uint32_t>("binning_y");
  m.roi_x_offset = r.value<std::uint32_t>("roi.x_offset");
  m.roi_y_offset = r.value<std::uint32_t>("roi.y_offset");
  m.roi_height = r.value<std::uint32_t>("roi.height");
  m.roi_width = r.value<std::uint32_t>("roi.width");
  m.roi_do_rectify = r.value<std::uint8_t>("roi.do_rectify") != 0;
  return m;
}

TfMessage decodeTfMessage(std::string_view cdr) {
  CdrReader r(cdr, kTfMessage);
  TfMessage m;
  // Each transform takes at least 4 + 4 + 4 + 4 + 7 * 8 bytes.
  const std::uint32_t n = r.count("transforms", 72, kMaxTransforms);
  for (std::uint32_t i = 0; i < n; ++i) {
    TransformStamped t;
    t.header = r.header();
    t.child_frame_id = r.string("transforms.child_frame_id");
    t.translation = r.doubles<3>("transforms.transform.translation");
    t.rotation = r.doubles<4>("transforms.transform.rotation");
    m.transforms.push_back(std::move(t));
  }
  return m;
}

Twist decodeTwist(std::string_view cdr) {
  CdrReader r(cdr, kTwist);
  Twist m;
  m.linear = r.doubles<3>("linear");
  m.angular = r.doubles<3>("angular");
  return m;
}

TwistStamped decodeTwistStamped(std::string_view cdr) {
  CdrReader r(cdr, kTwistStamped);
  TwistStamped m;
  m.header = r.header();
  m.twist.linear = r.doubles<3>("twist.linear");
  m.twist.angular = r.doubles<3>("twist.angular");
  return m;
}

String decodeString(std::string_view cdr) {
  CdrReader r(cdr, kString);
  return String{r.string("data")};
}

std::string offeredQosYaml(bool reliable, bool transient_local, int depth) {
  const char* const infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
  std::string yaml = "- history: keep_last\n  depth: " + std::to_string(depth);
  yaml += std::string("\n  reliability: ") + (reliable ? "reliable" : "best_effort");
  yaml += std::string("\n  durability: ") + (transient_local ? "transient_local" : "volatile");
  yaml += std::string("\n  deadline:") + infinite + "\n  lifespan:" + infinite;
  yaml += std::string("\n  liveliness: automatic\n  liveliness_lease_duration:") + infinite;
  yaml += "\n  avoid_ros_namespace_conventions: false\n";
  return yaml;
}

}  // namespace spir::ros2
