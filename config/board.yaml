# The marker board: the world ("board") frame of the product, and where the tissue model sits on it.
#
# The board frame is OpenCV 4.6's board object-point frame: origin at the outer corner of the first
# marker (top left when the sheet is read like a page), x to the right along the rows, y down the
# columns, z = x cross y pointing INTO the sheet (away from a camera that sees the printed face).
# Marker ids increase left to right, top row first, starting at first_id.
type: grid                  # grid (cv::aruco::GridBoard) or charuco (cv::aruco::CharucoBoard)
dictionary: DICT_4X4_50     # OpenCV's predefined dictionary name
markers_x: 6                # markers per row (charuco: squares per row)
markers_y: 5                # markers per column (charuco: squares per column)
marker_length: 0.040        # m, side of one marker (black border included)
marker_separation: 0.008    # m, gap between markers (charuco: square side is marker_length + marker_separation)
first_id: 0

# Where the tissue model's rest frame sits on the board: the transform board <- model, so that
# p_board = R * p_model + t. Tissue models are built with z up (out of the supporting plane, which
# is model z = 0), so the usual rotation is half a turn about x ([1, 0, 0, 0]): model z then points
# out of the printed face, towards the camera, and model y runs up the sheet.
# A recording may carry its own board.yaml (the set-up it was recorded with); it then wins over
# this file. See docs/decisions/0450-board-and-model-placement.md.
model_placement:
  translation_m: [0.140, 0.116, 0.0]      # the middle of the marker grid
  rotation_xyzw: [1.0, 0.0, 0.0, 0.0]     # unit quaternion, TUM order (qx qy qz qw)
