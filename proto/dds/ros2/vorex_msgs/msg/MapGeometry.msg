# vorex.wire.MapGeometry, plus whether it is there at all (is_set false: ignore the rest).
bool is_set
float64 resolution  # [m/cell]
Point2 origin       # [m]
uint32 width        # [cells]
uint32 height       # [cells]
