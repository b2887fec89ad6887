# The frame type and the FrameSource interface shared by all drivers.
tt_add_library(frame)
