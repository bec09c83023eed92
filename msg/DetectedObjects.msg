# Output of the perception node for one depth image.
Header header                    # frame of every point and pose below (usually "world")
bool table_found
float32[4] table_plane           # a x + b y + c z + d = 0, unit normal pointing up
DetectedObject[] objects
string message                   # why nothing was found, or "" when all went well
