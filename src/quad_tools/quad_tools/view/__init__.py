"""A live 3D view of a flight in the browser, on Rerun; and a recorded run's bag replayed into the same view.

scene.py says what each message becomes and where (pure); shapes.py draws the vehicle from its URDF;
log.py is the recording both the live view and the replay write through; live.py subscribes an
observer node; replay.py reads a bag; server.py serves the recording over gRPC with the web viewer.
"""
