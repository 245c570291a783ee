// Writes an MCAP file as `ros2 bag record` (rosbag2's MCAP storage) would
// for a stock ROS 2 robot, with Foxglove's own writer and CDR serialiser and
// no spir code: profile "ros2", ros2msg schemas with their dependencies,
// offered_qos_profiles on every channel, zstd chunks. The robot drives a
// quarter circle at 1 m/s (an Ackermann bicycle, wheelbase 1.0 m, steering
// 0.05 rad, a circle of 20 m radius) for 8 s; odometry at 50 Hz, a JPEG every 0.2 s, camera_info at
// 1 Hz, /tf_static, /robot_description, /cmd_vel at 10 Hz. Log times are
// the bag's receive times: the stamps plus 30 ms.
//
//   node write_rosbag.mjs OUT.mcap IMAGE.jpg TRUTH.json
import { McapWriter } from "@mcap/core";
import { MessageWriter } from "@foxglove/rosmsg2-serialization";
import { parse } from "@foxglove/rosmsg";
import * as zstd from "@foxglove/wasm-zstd";
import { open, readFile, writeFile, rename } from "node:fs/promises";

const [out, imageFile, truthFile] = process.argv.slice(2);
if (!out || !imageFile || !truthFile) {
  console.error("usage: node write_rosbag.mjs OUT.mcap IMAGE.jpg TRUTH.json");
  process.exit(2);
}
await zstd.isLoaded;

// The ROS 2 (Humble) message definitions, field lines only.
const rule = "=".repeat(80);
const msg = (name, text) => `${rule}\nMSG: ${name}\n${text}`;
const time = msg("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n");
const header = msg("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n") + time;
const vector3 = msg("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n");
const quaternion = msg("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n");
const twist = msg("geometry_msgs/Twist", "Vector3  linear\nVector3  angular\n") + vector3;
const definitions = {
  "nav_msgs/msg/Odometry":
    "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\n" +
    "geometry_msgs/TwistWithCovariance twist\n" + header +
    msg("geometry_msgs/PoseWithCovariance", "Pose pose\nfloat64[36] covariance\n") +
    msg("geometry_msgs/Pose", "Point position\nQuaternion orientation\n") +
    msg("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n") + quaternion +
    msg("geometry_msgs/TwistWithCovariance", "Twist twist\nfloat64[36] covariance\n") + twist,
  "sensor_msgs/msg/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data\n" + header,
  "sensor_msgs/msg/CameraInfo":
    "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\nfloat64[] d\n" +
    "float64[9]  k\nfloat64[9]  r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n" +
    "RegionOfInterest roi\n" + header +
    msg("sensor_msgs/RegionOfInterest", "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool do_rectify\n"),
  "tf2_msgs/msg/TFMessage":
    "geometry_msgs/TransformStamped[] transforms\n" +
    msg("geometry_msgs/TransformStamped", "std_msgs/Header header\nstring child_frame_id\nTransform transform\n") +
    header + msg("geometry_msgs/Transform", "Vector3 translation\nQuaternion rotation\n") + vector3 + quaternion,
  "std_msgs/msg/String": "string data\n",
  "geometry_msgs/msg/Twist": "Vector3  linear\nVector3  angular\n" + vector3,
};
const qos = (reliable, latched) =>
  `- history: 3\n  depth: 0\n  reliability: ${reliable ? 1 : 2}\n  durability: ${latched ? 1 : 2}\n` +
  "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n" +
  "  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n" +
  "  avoid_ros_namespace_conventions: false\n";

const handle = await open(`${out}.tmp`, "w");
let position = 0n;
const writable = {
  position: () => position,
  write: async (buffer) => {
    await handle.write(buffer);
    position += BigInt(buffer.byteLength);
  },
};
const writer = new McapWriter({
  writable,
  chunkSize: 256 * 1024,
  compressChunk: (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 3) }),
});
await writer.start({ profile: "ros2", library: "rosbag2 (emulated by @mcap/core)" });
const channels = {};
async function channel(topic, type, reliable = true, latched = false) {
  const schemaId = await writer.registerSchema({
    name: type, encoding: "ros2msg", data: new TextEncoder().encode(definitions[type]),
  });
  const id = await writer.registerChannel({
    topic, schemaId, messageEncoding: "cdr",
    metadata: new Map([["offered_qos_profiles", qos(reliable, latched)]]),
  });
  channels[topic] = { id, serialiser: new MessageWriter(parse(definitions[type], { ros2: true })) };
}
await channel("/odom", "nav_msgs/msg/Odometry", false);
await channel("/front_camera/image_raw/compressed", "sensor_msgs/msg/CompressedImage", false);
await channel("/front_camera/camera_info", "sensor_msgs/msg/CameraInfo", false);
await channel("/tf_static", "tf2_msgs/msg/TFMessage", true, true);
await channel("/robot_description", "std_msgs/msg/String", true, true);
await channel("/cmd_vel", "geometry_msgs/msg/Twist");
let sequence = 0;
const put = (topic, stampNs, message) =>
  writer.addMessage({
    channelId: channels[topic].id, sequence: sequence++,
    logTime: stampNs + 30_000_000n, publishTime: stampNs,
    data: channels[topic].serialiser.writeMessage(message),
  });
const stampOf = (ns) => ({ sec: Number(ns / 1_000_000_000n), nanosec: Number(ns % 1_000_000_000n) });

const start = 1_760_000_000_000_000_000n;  // a wall-clock stamp in 2025
const wheelbase = 1.0, steering = 0.05, speed = 1.0;
const yawRate = speed * Math.tan(steering) / wheelbase;
const radius = wheelbase / Math.tan(steering);
const poseAt = (t) => {
  const yaw = yawRate * t;
  return { x: radius * Math.sin(yaw), y: radius * (1 - Math.cos(yaw)), yaw };
};
// The camera: 1.2 m ahead of base_link, 0.9 m up, pitched 0.15 rad down;
// optical frame z forward, x right, y down.
const urdf = `<?xml version="1.0"?>
<robot name="stock_rover">
  <link name="base_link"><visual><origin xyz="0.5 0 0.35"/><geometry><box size="1.6 0.8 0.7"/></geometry></visual></link>
  <link name="front_left_wheel"/><link name="front_right_wheel"/>
  <link name="rear_left_wheel"/><link name="rear_right_wheel"/>
  <joint name="fl" type="revolute"><parent link="base_link"/><child link="front_left_wheel"/><origin xyz="1.0 0.35 0.2"/><axis xyz="0 0 1"/><limit lower="-0.6" upper="0.6" effort="1" velocity="1"/></joint>
  <joint name="fr" type="revolute"><parent link="base_link"/><child link="front_right_wheel"/><origin xyz="1.0 -0.35 0.2"/><axis xyz="0 0 1"/><limit lower="-0.6" upper="0.6" effort="1" velocity="1"/></joint>
  <joint name="rl" type="fixed"><parent link="base_link"/><child link="rear_left_wheel"/><origin xyz="0 0.35 0.2"/></joint>
  <joint name="rr" type="fixed"><parent link="base_link"/><child link="rear_right_wheel"/><origin xyz="0 -0.35 0.2"/></joint>
</robot>
`;
await put("/robot_description", start, { data: urdf });
// base_link -> front_camera_link (body) -> front_camera_optical (REP 103).
const pitch = 0.15;
await put("/tf_static", start, {
  transforms: [
    {
      header: { stamp: stampOf(start), frame_id: "base_link" }, child_frame_id: "front_camera_link",
      transform: { translation: { x: 1.2, y: 0, z: 0.9 },
                   rotation: { x: 0, y: Math.sin(pitch / 2), z: 0, w: Math.cos(pitch / 2) } },
    },
    {
      header: { stamp: stampOf(start), frame_id: "front_camera_link" }, child_frame_id: "front_camera_optical",
      transform: { translation: { x: 0, y: 0, z: 0 }, rotation: { x: -0.5, y: 0.5, z: -0.5, w: 0.5 } },
    },
  ],
});
const jpeg = new Uint8Array(await readFile(imageFile));
const truth = { wheelbase, steering, speed, camera: { x: 1.2, z: 0.9, pitch }, poses: [], images: [] };
const covariance = new Array(36).fill(0);
for (let i = 0; i <= 400; ++i) {
  const tNs = start + BigInt(i) * 20_000_000n;
  const t = i * 0.02;
  const p = poseAt(t);
  await put("/odom", tNs, {
    header: { stamp: stampOf(tNs), frame_id: "odom" }, child_frame_id: "base_link",
    pose: { pose: { position: { x: p.x, y: p.y, z: 0 },
                    orientation: { x: 0, y: 0, z: Math.sin(p.yaw / 2), w: Math.cos(p.yaw / 2) } }, covariance },
    twist: { twist: { linear: { x: speed, y: 0, z: 0 }, angular: { x: 0, y: 0, z: yawRate } }, covariance },
  });
  truth.poses.push({ t, ...p });
  if (i % 50 === 0) {
    await put("/front_camera/camera_info", tNs, {
      header: { stamp: stampOf(tNs), frame_id: "front_camera_optical" }, height: 48, width: 64,
      distortion_model: "plumb_bob", d: [0, 0, 0, 0, 0],
      k: [30, 0, 32, 0, 30, 24, 0, 0, 1], r: [1, 0, 0, 0, 1, 0, 0, 0, 1],
      p: [30, 0, 32, 0, 0, 30, 24, 0, 0, 0, 1, 0], binning_x: 0, binning_y: 0,
      roi: { x_offset: 0, y_offset: 0, height: 0, width: 0, do_rectify: false },
    });
  }
  if (i % 10 === 5) {  // the image's stamp is its capture time, 10 ms before this odometry
    const captureNs = tNs - 10_000_000n;
    await put("/front_camera/image_raw/compressed", captureNs, {
      header: { stamp: stampOf(captureNs), frame_id: "front_camera_optical" }, format: "rgb8; jpeg compressed bgr8",
      data: jpeg,
    });
    truth.images.push({ t: t - 0.01, ...poseAt(t - 0.01) });
  }
  if (i % 5 === 0) {
    await put("/cmd_vel", tNs, { linear: { x: speed, y: 0, z: 0 }, angular: { x: 0, y: 0, z: yawRate } });
  }
}
await writer.end();
await handle.close();
await rename(`${out}.tmp`, out);
await writeFile(`${truthFile}.tmp`, JSON.stringify(truth));
await rename(`${truthFile}.tmp`, truthFile);
