# vorex.wire.Point2: a point in "map" [m].
float64 x
float64 y
