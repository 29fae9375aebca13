"""Vision companion of the vehicle (the Raspberry Pi 4 + IMX519 of the thesis, ch. 2.4, 5.1).

One module per job; every module imports OpenCV (cv2) and numpy inside its functions
or at its own top, never here, so ``import aerohook`` stays cheap:

- ``camera_model``  intrinsics K (eq 3.95 / 4.8) and distortion, camera.yaml I/O
- ``dictionaries``  ArUco dictionary names
- ``sources``       frame sources: folder, video, v4l2, picamera2, sim
- ``detect``        ArucoDetector + solvePnPGeneric(IPPE_SQUARE), ambiguity, prior
- ``marker_map``    marker map (TOML): id -> pose in {W}, size, pallet flag
- ``vehicle_pose``  markers -> body pose in {W} (several markers fused), covariance
- ``calibration``   ChArUco calibration; ``calibrate_cli`` the ``calibrate camera`` command
- ``printing``      printable ChArUco board and markers
- ``render``        the test / simulation renderer (marker texture through K and distortion)
- ``link``          MAVLink companion link: TIMESYNC, VISION_POSITION_ESTIMATE, LANDING_TARGET
- ``runner``        ``vision run``: frames -> link
- ``tracking``      region-of-interest search around the predicted markers
- ``bench``         ``aerohook bench vision``
- ``sim_camera``    camera in the loop of the SITL
"""
