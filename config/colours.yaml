# Colour classes of the colour_blobs perception plugin (plugins/colour_blobs/README.md):
# one prism in HSV per class, as the simbody plant renders a colour lit and shaded (its
# faces keep their hue and saturation and darken to 45 % of the colour).
#   hue: degrees [lo, hi), read around the circle: [340, 15] and [-20, 15] both pass 0;
#        `any` (or no hue) for every hue
#   saturation, value: 0..255 on OpenCV's 8-bit scale (S = 255·(max-min)/max, V = max)
#   display: red, green, blue of the class in overlays
# Where two prisms overlap, the class listed first wins.
#
# The Moon's floor (grey, S = 0), its sky (V < 20), its cliffs and rocks (hue 20-35,
# S < 35) and the lab's floor, wall and table (S < 160 at hue 26-60) are in no class.
# White is the bright achromatic: its shaded side is the floor's grey, and belongs to no
# class. Silver is bluish grey (the spoon; also the robot's own links).
rhr_colours: 1
classes:
  - { name: red,    hue: [340, 15],  saturation: [110, 255], value: [50, 255], display: [255, 0, 0] }
  - { name: orange, hue: [15, 45],   saturation: [170, 255], value: [50, 255], display: [255, 140, 0] }
  - { name: yellow, hue: [45, 75],   saturation: [110, 255], value: [50, 255], display: [255, 230, 0] }
  - { name: green,  hue: [75, 165],  saturation: [90, 255],  value: [40, 255], display: [0, 200, 0] }
  - { name: blue,   hue: [190, 265], saturation: [110, 255], value: [40, 255], display: [40, 90, 255] }
  - { name: white,  hue: any,        saturation: [0, 40],    value: [216, 255], display: [255, 255, 255] }
  - { name: silver, hue: [180, 300], saturation: [5, 50],    value: [70, 215], display: [170, 170, 210] }
