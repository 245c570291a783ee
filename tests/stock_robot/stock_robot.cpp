// A stock ROS 2 robot for the station's tests, as a ROS 2 robot on Cyclone
// DDS appears on the wire: written from the ROS 2 message definitions (the
// IDL beside this file, in rosidl_generator_dds_idl's layout) and the QoS
// that ROS 2's nodes use, on Cyclone's C API directly. It shares no code with
// spir: not spir_robot's messages, QoS or DDS layer.
//
//   /odom                       nav_msgs/Odometry, default QoS (reliable, volatile,
//                               keep last 10), 50 Hz, base_link in odom
//   /camera/image_raw/compressed  sensor_msgs/CompressedImage, sensor-data QoS
//                               (best effort, keep last 5), 2 Hz, JPEG
//   /camera/camera_info         sensor_msgs/CameraInfo with each image, sensor-data QoS
//   /tf_static                  tf2_msgs/TFMessage, reliable, transient local, depth 1
//                               (tf2's static broadcaster): base_link -> camera_link ->
//                               camera_optical_frame
//   /robot_description          std_msgs/String, reliable, transient local, depth 1
//                               (robot_state_publisher): a skid-steer URDF
//   /cmd_vel                    geometry_msgs/Twist or TwistStamped, default QoS (read)
//
// It answers no clock probe; its stamps are its wall clock. It drives a
// fixed circle (0.8 m/s, 0.1 rad/s) whatever it is told, and writes what it
// published and received:
//   truth.csv      wall_s,x,y,yaw for every odometry sample
//   commands.csv   wall_s,linear_x,angular_z,stamp_s (stamp_s: TwistStamped only)
//   emulator.json  first_image_wall_s, counts
//
// A link's latency can be put in front of it: --state-delay and --image-delay
// hold each sample that long before it is published (the network between a
// robot and its station, not the robot; stamps stay the capture times).
//
//   stock_robot --domain N --duration S --out DIR [--command-type twist|twist-stamped]
//               [--no-type-info] [--camera-info-change-at S] [--odom-topic NAME]
//               [--image-interval S] [--state-delay S] [--image-delay S]
#include "builtin_interfaces/msg/Time_.h"
#include "geometry_msgs/msg/TwistStamped_.h"
#include "geometry_msgs/msg/Twist_.h"
#include "nav_msgs/msg/Odometry_.h"
#include "sensor_msgs/msg/CameraInfo_.h"
#include "sensor_msgs/msg/CompressedImage_.h"
#include "std_msgs/msg/String_.h"
#include "tf2_msgs/msg/TFMessage_.h"

#include <dds/dds.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#if defined(__SANITIZE_ADDRESS__)
// What Cyclone DDS (an uninstrumented system library) keeps until exit is its own.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libddsc.so\n";
}
#endif

namespace {

struct Options {
  unsigned domain = 0;
  double duration = 10.0;
  std::string out = ".";
  std::string command_type = "twist";
  bool type_info = true;
  double camera_info_change_at = -1.0;
  std::string odom_topic = "rt/odom";
  double image_interval = 0.5;
  double state_delay = 0.0;
  double image_delay = 0.0;
};

double wallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

builtin_interfaces_msg_dds__Time_ stampOf(double t) {
  builtin_interfaces_msg_dds__Time_ s{};
  s.sec = static_cast<int32_t>(std::floor(t));
  s.nanosec = static_cast<uint32_t>(std::min(999999999.0, std::round((t - s.sec) * 1e9)));
  return s;
}

void die(const std::string& what, dds_return_t rc) {
  std::fprintf(stderr, "stock_robot: %s: %s\n", what.c_str(), dds_strretcode(rc));
  std::exit(2);
}

dds_entity_t must(dds_entity_t e, const std::string& what) {
  if (e < 0) die(what, e);
  return e;
}

// rmw_cyclonedds sends no type information: such a peer matches by type name.
const dds_topic_descriptor_t* descriptor(const dds_topic_descriptor_t& d, bool type_info) {
  if (type_info) return &d;
  static std::map<const void*, std::unique_ptr<dds_topic_descriptor_t>> stripped;
  auto& copy = stripped[&d];
  if (!copy) {
    copy.reset(new dds_topic_descriptor_t{d.m_size,
                                          d.m_align,
                                          d.m_flagset & ~DDS_TOPIC_XTYPES_METADATA,
                                          d.m_nkeys,
                                          d.m_typename,
                                          d.m_keys,
                                          d.m_nops,
                                          d.m_ops,
                                          d.m_meta,
                                          {nullptr, 0},
                                          {nullptr, 0},
                                          d.restrict_data_representation});
  }
  return copy.get();
}

enum class Profile { kDefault, kSensorData, kLatched };

dds_qos_t* qos(Profile p) {
  dds_qos_t* q = dds_create_qos();
  switch (p) {
    case Profile::kDefault:  // rmw_qos_profile_default
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case Profile::kSensorData:  // rmw_qos_profile_sensor_data
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 5);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      break;
    case Profile::kLatched:  // tf2 static broadcaster, robot_state_publisher
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 1);
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      break;
  }
  return q;
}

struct Node {
  const Options& o;
  dds_entity_t participant;
  // A writer or a reader of `type` on `topic` with one of ROS 2's profiles.
  dds_entity_t endpoint(const dds_topic_descriptor_t& type, const std::string& topic, Profile p,
                        bool writer) {
    const dds_entity_t t = must(dds_create_topic(participant, descriptor(type, o.type_info),
                                                 topic.c_str(), nullptr, nullptr),
                                "topic " + topic);
    dds_qos_t* q = qos(p);
    const dds_entity_t e = writer ? dds_create_writer(participant, t, q, nullptr)
                                  : dds_create_reader(participant, t, q, nullptr);
    dds_delete_qos(q);
    return must(e, (writer ? "writer " : "reader ") + topic);
  }
  dds_entity_t writer(const dds_topic_descriptor_t& type, const std::string& topic, Profile p) {
    return endpoint(type, topic, p, true);
  }
  dds_entity_t reader(const dds_topic_descriptor_t& type, const std::string& topic, Profile p) {
    return endpoint(type, topic, p, false);
  }
};

void write(dds_entity_t w, const void* sample, const char* what) {
  const dds_return_t rc = dds_write(w, sample);
  if (rc < 0) die(std::string("write ") + what, rc);
}

// A skid-steer base: the body and four wheels on continuous joints (no steering).
std::string urdfText() {
  std::string urdf = R"(<?xml version="1.0"?>
<robot name="stock_rover">
  <link name="base_link"/>
  <link name="chassis"><visual><origin xyz="0 0 0" rpy="0 0 0"/>
    <geometry><box size="0.9 0.5 0.3"/></geometry>
    <material name="yellow"><color rgba="0.9 0.7 0.1 1"/></material></visual></link>
  <joint name="chassis_joint" type="fixed"><parent link="base_link"/><child link="chassis"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/></joint>
)";
  const struct {
    const char* name;
    const char* xyz;
  } wheels[] = {{"front_left_wheel", "0.25 0.3 0.15"},
                {"front_right_wheel", "0.25 -0.3 0.15"},
                {"rear_left_wheel", "-0.25 0.3 0.15"},
                {"rear_right_wheel", "-0.25 -0.3 0.15"}};
  for (const auto& w : wheels) {
    const std::string name = w.name;
    urdf += "  <link name=\"" + name +
            "\"><visual><origin xyz=\"0 0 0\" rpy=\"1.5708 0 0\"/>\n"
            "    <geometry><cylinder radius=\"0.15\" length=\"0.1\"/></geometry></visual></link>\n"
            "  <joint name=\"" +
            name +
            "_joint\" type=\"continuous\"><parent link=\"base_link\"/>\n"
            "    <child link=\"" +
            name + "\"/><origin xyz=\"" + w.xyz +
            "\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/></joint>\n";
  }
  return urdf + "</robot>\n";
}

geometry_msgs_msg_dds__TransformStamped_ transform(const char* parent, const char* child, double x,
                                                   double y, double z, double qx, double qy,
                                                   double qz, double qw, double t) {
  geometry_msgs_msg_dds__TransformStamped_ s{};
  s.header.stamp = stampOf(t);
  s.header.frame_id = const_cast<char*>(parent);
  s.child_frame_id = const_cast<char*>(child);
  s.transform.translation = {x, y, z};
  s.transform.rotation = {qx, qy, qz, qw};
  return s;
}

// A ground of tiles and a horizon, with the time written on it.
std::vector<unsigned char> cameraImage(double t) {
  cv::Mat img(480, 640, CV_8UC3, cv::Scalar(200, 170, 120));
  cv::rectangle(img, {0, 240}, {640, 480}, cv::Scalar(70, 110, 80), cv::FILLED);
  for (int x = 0; x < 640; x += 40)
    cv::line(img, {x, 240}, {320 + (x - 320) * 4, 480}, {40, 60, 40}, 2);
  char text[32];
  std::snprintf(text, sizeof text, "t=%.1f", t);
  cv::putText(img, text, {20, 40}, cv::FONT_HERSHEY_SIMPLEX, 1.0, {0, 0, 0}, 2);
  std::vector<unsigned char> jpeg;
  if (!cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80})) {
    std::fprintf(stderr, "stock_robot: JPEG encoding failed\n");
    std::exit(2);
  }
  return jpeg;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "stock_robot: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--domain")
      o.domain = static_cast<unsigned>(std::stoul(next()));
    else if (a == "--duration")
      o.duration = std::stod(next());
    else if (a == "--out")
      o.out = next();
    else if (a == "--command-type")
      o.command_type = next();
    else if (a == "--no-type-info")
      o.type_info = false;
    else if (a == "--camera-info-change-at")
      o.camera_info_change_at = std::stod(next());
    else if (a == "--odom-topic")
      o.odom_topic = next();
    else if (a == "--image-interval")
      o.image_interval = std::stod(next());
    else if (a == "--state-delay")
      o.state_delay = std::stod(next());
    else if (a == "--image-delay")
      o.image_delay = std::stod(next());
    else {
      std::fprintf(stderr, "stock_robot: unknown option %s\n", a.c_str());
      std::exit(2);
    }
  }
  return o;
}

// The robot: its endpoints, what it holds for the link, what it writes out.
class Emulator {
 public:
  explicit Emulator(const Options& o)
      : o_(o),
        node_{o, must(dds_create_participant(o.domain, nullptr, nullptr), "participant")},
        odom_(node_.writer(nav_msgs_msg_dds__Odometry__desc, o.odom_topic, Profile::kDefault)),
        image_(node_.writer(sensor_msgs_msg_dds__CompressedImage__desc,
                            "rt/camera/image_raw/compressed", Profile::kSensorData)),
        info_(node_.writer(sensor_msgs_msg_dds__CameraInfo__desc, "rt/camera/camera_info",
                           Profile::kSensorData)),
        stamped_(o.command_type == "twist-stamped"),
        cmd_(stamped_ ? node_.reader(geometry_msgs_msg_dds__TwistStamped__desc, "rt/cmd_vel",
                                     Profile::kDefault)
                      : node_.reader(geometry_msgs_msg_dds__Twist__desc, "rt/cmd_vel",
                                     Profile::kDefault)),
        start_(wallNow()),
        next_image_(start_ + 0.5),
        truth_(o.out + "/truth.csv"),
        commands_(o.out + "/commands.csv") {
    truth_ << "wall_s,x,y,yaw\n";
    commands_ << "wall_s,linear_x,angular_z,stamp_s\n";
  }
  ~Emulator() { dds_delete(node_.participant); }

  // Latched, once: the camera mount on /tf_static and the URDF.
  void describe() {
    // The camera 0.3 m ahead of base_link, 1.2 m up, pitched 0.1 rad down; the
    // optical frame turned from it as REP 103 says (z forward, x right, y down).
    const double h = 0.05;  // half the pitch
    geometry_msgs_msg_dds__TransformStamped_ mounts[2] = {
        transform("base_link", "camera_link", 0.3, 0.0, 1.2, 0.0, std::sin(h), 0.0, std::cos(h),
                  start_),
        transform("camera_link", "camera_optical_frame", 0, 0, 0, -0.5, 0.5, -0.5, 0.5, start_)};
    tf2_msgs_msg_dds__TFMessage_ tf{};
    tf.transforms._buffer = mounts;
    tf.transforms._length = tf.transforms._maximum = 2;
    write(node_.writer(tf2_msgs_msg_dds__TFMessage__desc, "rt/tf_static", Profile::kLatched), &tf,
          "tf_static");
    std::string text = urdfText();
    std_msgs_msg_dds__String_ description{};
    description.data = text.data();
    write(node_.writer(std_msgs_msg_dds__String__desc, "rt/robot_description", Profile::kLatched),
          &description, "robot_description");
  }

  void run() {
    for (double now = wallNow(); now - start_ < o_.duration; now = wallNow()) {
      odometry(now);
      images(now);
      commands(now);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  bool finish() {
    truth_.close();
    commands_.close();
    std::ofstream summary(o_.out + "/emulator.json");
    summary << "{\"first_image_wall_s\": " << std::to_string(first_image_)
            << ", \"start_wall_s\": " << std::to_string(start_) << ", \"odometry\": " << odoms_
            << ", \"images\": " << images_ << ", \"commands_received\": " << received_ << "}\n";
    summary.close();
    return truth_ && commands_ && summary;
  }

 private:
  // A fixed circle, 0.8 m/s at 0.1 rad/s, whatever it is told.
  void odometry(double now) {
    const double v = 0.8, w = 0.1;
    const double yaw = w * (now - start_);
    const double x = v / w * std::sin(yaw), y = v / w * (1.0 - std::cos(yaw));
    nav_msgs_msg_dds__Odometry_ m{};
    m.header.stamp = stampOf(now);
    m.header.frame_id = const_cast<char*>("odom");
    m.child_frame_id = const_cast<char*>("base_link");
    m.pose.pose.position = {x, y, 0.0};
    m.pose.pose.orientation = {0.0, 0.0, std::sin(yaw / 2), std::cos(yaw / 2)};
    m.twist.twist.linear.x = v;
    m.twist.twist.angular.z = w;
    held_states_.emplace_back(now + o_.state_delay, m);
    while (!held_states_.empty() && held_states_.front().first <= now) {
      write(odom_, &held_states_.front().second, "odom");
      held_states_.pop_front();
      ++odoms_;
    }
    char line[128];
    std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%.6f\n", now, x, y, yaw);
    truth_ << line;
  }

  // A capture every image_interval; each published with its camera_info
  // (fx 400, or 300 after --camera-info-change-at) once its delay is over.
  void images(double now) {
    const double t = now - start_;
    if (now >= next_image_) {
      next_image_ += o_.image_interval;
      const bool changed = o_.camera_info_change_at >= 0.0 && t >= o_.camera_info_change_at;
      held_images_.push_back({now + o_.image_delay, now, changed ? 300.0 : 400.0, cameraImage(t)});
    }
    while (!held_images_.empty() && held_images_.front().due <= now) {
      const HeldImage& h = held_images_.front();
      double d[5] = {0, 0, 0, 0, 0};
      sensor_msgs_msg_dds__CameraInfo_ ci{};
      ci.header.stamp = stampOf(h.stamp);
      ci.header.frame_id = const_cast<char*>("camera_optical_frame");
      ci.width = 640;
      ci.height = 480;
      ci.distortion_model = const_cast<char*>("plumb_bob");
      ci.d._buffer = d;
      ci.d._length = ci.d._maximum = 5;
      const double k[9] = {h.f, 0, 320, 0, h.f, 240, 0, 0, 1};
      std::memcpy(ci.k, k, sizeof k);
      ci.r[0] = ci.r[4] = ci.r[8] = 1.0;
      const double p[12] = {h.f, 0, 320, 0, 0, h.f, 240, 0, 0, 0, 1, 0};
      std::memcpy(ci.p, p, sizeof p);
      write(info_, &ci, "camera_info");
      sensor_msgs_msg_dds__CompressedImage_ im{};
      im.header = ci.header;
      im.format = const_cast<char*>("rgb8; jpeg compressed bgr8");
      im.data._buffer = const_cast<unsigned char*>(h.jpeg.data());
      im.data._length = im.data._maximum = static_cast<uint32_t>(h.jpeg.size());
      write(image_, &im, "image");
      if (first_image_ < 0.0) first_image_ = now;
      ++images_;
      held_images_.pop_front();
    }
  }

  // Every command that arrived, as it arrived.
  void commands(double now) {
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    const dds_return_t n = dds_take(cmd_, samples, infos, 16, 16);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      ++received_;
      double lx = 0, az = 0, st = 0;
      if (stamped_) {
        const auto* c = static_cast<const geometry_msgs_msg_dds__TwistStamped_*>(samples[i]);
        lx = c->twist.linear.x;
        az = c->twist.angular.z;
        st = c->header.stamp.sec + 1e-9 * c->header.stamp.nanosec;
      } else {
        const auto* c = static_cast<const geometry_msgs_msg_dds__Twist_*>(samples[i]);
        lx = c->linear.x;
        az = c->angular.z;
      }
      char line[128];
      std::snprintf(line, sizeof line, "%.6f,%.6f,%.6f,%.6f\n", now, lx, az, st);
      commands_ << line;
    }
    if (n > 0) dds_return_loan(cmd_, samples, n);
  }

  struct HeldImage {
    double due;
    double stamp;
    double f;  // the focal length its camera_info gives
    std::vector<unsigned char> jpeg;
  };

  const Options& o_;
  Node node_;
  dds_entity_t odom_, image_, info_;
  bool stamped_;
  dds_entity_t cmd_;
  double start_;
  double next_image_;
  std::ofstream truth_;
  std::ofstream commands_;
  // Samples held for the link's latency.
  std::deque<std::pair<double, nav_msgs_msg_dds__Odometry_>> held_states_;
  std::deque<HeldImage> held_images_;
  double first_image_ = -1.0;
  long odoms_ = 0, images_ = 0, received_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  Emulator robot(o);
  robot.describe();
  robot.run();
  if (!robot.finish()) {
    std::fprintf(stderr, "stock_robot: writing to %s failed\n", o.out.c_str());
    return 2;
  }
  return 0;
}
