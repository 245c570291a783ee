<robot name="outside">
  <link name="base_link">
    <visual><geometry><mesh filename="/dev/zero"/></geometry></visual>
  </link>
</robot>
