// The object-order renderer ("for each slice, its contribution to the image"): planes perpendicular to the
// view direction at a fixed spacing, each sampled through every layer as the march samples them
// (sampleOptics, closeStep) and composited into the image back to front. With an orthographic camera and
// the same spacing its samples are the march's, so the images agree to rounding; with a perspective camera
// the planes stand where the march's spheres of equal distance do not.
#pragma once
#include "brume/io/image.h"

namespace brume {

struct Camera;
struct RenderPlan;
struct FilmDesc;
struct RenderOptions;
struct RenderStats;

// Slices at spacing (integrator step) cells of the finest layer along the view direction, the first at
// depth jitter * spacing from the camera plane.
Image renderSlices(const Camera& camera, const RenderPlan& plan, const FilmDesc& film, const RenderOptions& opts,
                   RenderStats& stats, double jitter = 0.0);

} // namespace brume
