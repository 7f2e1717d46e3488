//! Arm-camera perception for the Continuum rover: turns camera frames into the observations the
//! knowledge network consumes, namely rock instances with discretised features (circularity, size,
//! colour) from SLIC superpixel segmentation, and a discretised UV level from UV-lit frames. It
//! depends only on `hal` for the frame type and never prints; callers receive values and errors.
