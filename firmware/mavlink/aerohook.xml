<?xml version="1.0"?>
<!-- aerohook MAVLink dialect: what common.xml lacks (arm joint state and targets,
     estimator health). Message ids in the private range 42000+ agreed for this
     project; C and Python code are generated from this file by mavgen at build time. -->
<mavlink>
  <include>common.xml</include>
  <version>3</version>
  <dialect>0</dialect>
  <messages>
  </messages>
</mavlink>
