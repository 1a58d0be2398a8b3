// usdies: evaluating a baked photometric light (PhotometricLightAPI) in a shader.
//
// Listings 22 and 23 of Filament's design document (section "Photometric lights"): the light's
// intensity towards a direction is
//
//     I(l) = photometric:baked:intensity x texture(direction)        candela (cd)
//
// and a Lambertian surface point receives the irradiance
//
//     E = I(l) x max(0, n . l) / d^2                                 lux (lm/m2)
//
// with l the unit vector from the surface to the light and d their distance in metres.
// These conventions are the ones usdies/render/stage.py (the numpy reference renderer) uses,
// so a GL render of a processed stage matches it to float precision.
//
// Version-agnostic GLSL: no #version line, no extensions; it compiles as "#version 330 core"
// (and as "#version 300 es" with a default float precision) when that line is prepended;
// textures are read with textureLod only.
//
// --- What the engine reads from the stage (photometric:baked:*) ------------------------------
//
//   photometric:baked:texture    the profile texture, one channel, values 0..1 (PNG 8/16 bit,
//                                EXR half/float). Upload its FIRST image row as texture row 0
//                                (t = 0), i.e. as the rows come out of OpenImageIO, no flip.
//   photometric:baked:layout     "1d" -> getPhotometricAttenuation1D, "2d" -> ...2D
//   photometric:baked:intensity  cd that a texel value of 1 stands for (maxIntensity x
//                                multiplier, Filament's listing 23); the `intensity` input.
//
// --- Sampler state the engine must set --------------------------------------------------------
//
//   1D texture (an N x 1 image, bound as a sampler2D of height 1):
//       GL_TEXTURE_MIN_FILTER = GL_MAG_FILTER = GL_LINEAR (no mipmaps needed),
//       GL_TEXTURE_WRAP_S = GL_TEXTURE_WRAP_T = GL_CLAMP_TO_EDGE.
//       Texel i is at gamma = (i + 0.5) x 180 / N degrees, i.e. u = gamma / 180 with texel
//       centres at (i + 0.5) / N, exactly GL's convention.
//   2D texture (W x H latitude-longitude image):
//       GL_LINEAR filtering, GL_TEXTURE_WRAP_S = GL_REPEAT (C wraps at 360 degrees),
//       GL_TEXTURE_WRAP_T = GL_CLAMP_TO_EDGE (gamma is clamped at 0 and 180 degrees).
//       Column i is at C = (i + 0.5) x 360 / W, row j at gamma = (j + 0.5) x 180 / H; row 0
//       (the first row of the image file) is the row nearest gamma = 0, the light's -Z axis.
//
// --- The light's frame ------------------------------------------------------------------------
//
//   UsdLux's: the light emits along its local -Z (gamma = 0), C = 0 points along local +X and
//   C = 90 along local +Y. From the light prim's local-to-world matrix M
//   (UsdGeom.Xformable.ComputeLocalToWorldTransform), which USD stores for ROW vectors
//   (p_world = p_local * M, translation in M[3][0..2]):
//
//       lightPositionWorld = (M[3][0], M[3][1], M[3][2])                  metres, world space
//       row k of M[0..2][0..2], normalised = the light's local axis k in world space
//       worldToLight = the mat3 whose ROWS are those three unit axes, so that
//                      worldToLight * v_world = v_light (GLSL column-vector multiplication).
//
//   Because GLSL matrices are column-major, the 9 floats of worldToLight in GLSL order are the
//   normalised axes laid out as columns: upload transpose(axes) in row-major (C) order, or
//   axes with transpose = GL_TRUE in glUniformMatrix3fv.

#ifndef USDIES_PHOTOMETRIC_GLSL
#define USDIES_PHOTOMETRIC_GLSL

// Light-frame direction of a world-space vector from the light to the surface.
//   lightToSurfaceWorld: world space, any non-zero length (metres or unitless); normalised here.
//   worldToLight:        world -> light frame rotation (rows: the light's unit axes in world).
// Returns a unit vector in the light's frame.
vec3 usdiesPhotometricLocalDirection(vec3 lightToSurfaceWorld, mat3 worldToLight) {
    return normalize(worldToLight * lightToSurfaceWorld);
}

// Vertical angle gamma, in degrees 0..180, of a unit light-frame direction: the angle from the
// light's -Z axis. Equal to degrees(acos(-local.z)), written with atan so that it stays precise
// near the poles (acos loses half the float mantissa there).
float usdiesPhotometricGamma(vec3 local) {
    return degrees(atan(length(local.xy), -local.z));
}

// Listing 22, 1D: the baked texture's value (0..1, dimensionless) towards the surface.
//   profile:             the 1D baked texture (N x 1, GL_LINEAR, GL_CLAMP_TO_EDGE on s and t).
//   lightToSurfaceWorld: world space vector from the light's position to the surface point,
//                        any non-zero length.
//   worldToLight:        world -> light frame rotation (see the header).
float getPhotometricAttenuation1D(sampler2D profile, vec3 lightToSurfaceWorld,
                                  mat3 worldToLight) {
    vec3 local = usdiesPhotometricLocalDirection(lightToSurfaceWorld, worldToLight);
    float u = usdiesPhotometricGamma(local) / 180.0;           // gamma / 180, 0..1
    // level 0 explicitly: no mip selection from screen-space derivatives of a direction
    return textureLod(profile, vec2(u, 0.5), 0.0).r;
}

// Listing 22, 2D: the baked texture's value (0..1, dimensionless) towards the surface.
//   profile:             the 2D baked texture (W x H, GL_LINEAR, GL_REPEAT on s,
//                        GL_CLAMP_TO_EDGE on t, row 0 = gamma nearest 0).
//   lightToSurfaceWorld: world space vector from the light's position to the surface point,
//                        any non-zero length.
//   worldToLight:        world -> light frame rotation (see the header).
float getPhotometricAttenuation2D(sampler2D profile, vec3 lightToSurfaceWorld,
                                  mat3 worldToLight) {
    vec3 local = usdiesPhotometricLocalDirection(lightToSurfaceWorld, worldToLight);
    float gamma = usdiesPhotometricGamma(local);               // degrees, 0..180
    // C, degrees in [0, 360): from local +X towards +Y. atan(0, 0) is undefined in GLSL, so
    // on the axis itself (where every C plane meets) take C = 0.
    float c = 0.0;
    if (dot(local.xy, local.xy) > 0.0) {
        c = degrees(atan(local.y, local.x));
        if (c < 0.0) {
            c += 360.0;
        }
    }
    // u wraps through GL_REPEAT on s, v is clamped through GL_CLAMP_TO_EDGE on t
    return textureLod(profile, vec2(c / 360.0, gamma / 180.0), 0.0).r;
}

// Listing 23 and Filament's equation 67: the irradiance one baked photometric light adds at a
// surface point, in lux (lm/m2):  intensity x attenuation x max(0, N . L) / d^2.
//   profile:              the baked texture (photometric:baked:texture), sampler state as above.
//   is2D:                 photometric:baked:layout == "2d" (false for "1d").
//   intensity:            photometric:baked:intensity, candela (cd).
//   lightPositionWorld:   the light's origin, metres, world space (translation of its
//                         local-to-world matrix).
//   worldToLight:         world -> light frame rotation (see the header).
//   surfacePositionWorld: the shaded point, metres, world space.
//   surfaceNormalWorld:   the surface's unit normal, world space (for two-sided surfaces,
//                         flip it towards the eye before calling).
// Multiply by albedo / pi for a Lambertian surface's radiance (luminance, cd/m2).
float evaluatePhotometricLight(sampler2D profile, bool is2D, float intensity,
                               vec3 lightPositionWorld, mat3 worldToLight,
                               vec3 surfacePositionWorld, vec3 surfaceNormalWorld) {
    vec3 toLight = lightPositionWorld - surfacePositionWorld;   // metres, world space
    float d2 = dot(toLight, toLight);                           // m2
    if (d2 <= 0.0) {
        return 0.0;
    }
    vec3 L = toLight * inversesqrt(d2);
    float NoL = max(dot(surfaceNormalWorld, L), 0.0);
    float attenuation = is2D
        ? getPhotometricAttenuation2D(profile, -toLight, worldToLight)
        : getPhotometricAttenuation1D(profile, -toLight, worldToLight);
    return intensity * attenuation * NoL / d2;
}

#endif // USDIES_PHOTOMETRIC_GLSL
