<?xml version="1.0"?>
<opencv_storage>
<image_width>64<?xml version=