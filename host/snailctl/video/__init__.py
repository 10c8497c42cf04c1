"""The feet from video: a virtual camera that films the simulated robot (render, camera) and a tracker that
finds coloured markers in a video and turns them into millimetres along the rail (colours, track). OpenCV
(`opencv-python-headless`, the `video` extra) is imported by the modules that use it, never here."""
