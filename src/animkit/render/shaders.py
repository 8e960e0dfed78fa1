"""GLSL 3.30 sources of the renderer.

Mesh vertex shader: morph (base + w0 * target_a + w1 * target_b, the two frames
in play bound as vertex attributes), then linear blend skinning with up to 8
influences read from a joint palette texture (RGBA32F, 6 texels per joint:
the 3 rows of the skinning matrix, then the 3 rows of its normal matrix), or
dual-quaternion skinning (``u_method`` 1: texels 0-2 hold each joint's real and
dual quaternions and its uniform scale), or the node's rigid world matrix.  The same arithmetic as ``animkit.anim``'s CPU
path, so both pictures agree.
"""

MESH_VS = """
#version 330
layout(location = 0) in vec3 in_pos;
layout(location = 1) in vec3 in_nrm;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in vec4 in_col;
layout(location = 4) in uvec4 in_j0;
layout(location = 5) in vec4 in_w0;
layout(location = 6) in uvec4 in_j1;
layout(location = 7) in vec4 in_w1;
layout(location = 8) in vec3 in_dpa;
layout(location = 9) in vec3 in_dpb;
layout(location = 10) in vec3 in_dna;
layout(location = 11) in vec3 in_dnb;

uniform mat4 u_view_proj;
uniform mat4 u_model;
uniform mat3 u_normal_mat;
uniform int u_skinned;      // 0 rigid, 1 skinned (palette)
uniform int u_method;       // 0 linear blend, 1 dual quaternions
uniform int u_influences;   // 4 or 8
uniform int u_morph;        // 0 none, 1 positions, 2 positions and normals
uniform vec2 u_morph_w;
uniform sampler2D u_palette;

out vec3 v_pos;
out vec3 v_nrm;
out vec2 v_uv;
out vec4 v_col;

void blend(inout mat3x4 m, inout mat3x4 nm, uint j, float w) {
    if (w == 0.0) return;
    int row = int(j);
    m += w * mat3x4(texelFetch(u_palette, ivec2(0, row), 0), texelFetch(u_palette, ivec2(1, row), 0),
                    texelFetch(u_palette, ivec2(2, row), 0));
    nm += w * mat3x4(texelFetch(u_palette, ivec2(3, row), 0), texelFetch(u_palette, ivec2(4, row), 0),
                     texelFetch(u_palette, ivec2(5, row), 0));
}

void blend_dq(inout vec4 r, inout vec4 d, inout float s, vec4 pivot, uint j, float w) {
    if (w == 0.0) return;
    int row = int(j);
    vec4 qr = texelFetch(u_palette, ivec2(0, row), 0);
    float sw = dot(qr, pivot) < 0.0 ? -w : w;   // the hemisphere of the first influence
    r += sw * qr;
    d += sw * texelFetch(u_palette, ivec2(1, row), 0);
    s += w * texelFetch(u_palette, ivec2(2, row), 0).x;
}

vec3 qrot(vec4 q, vec3 v) {
    return v + 2.0 * cross(q.xyz, cross(q.xyz, v) + q.w * v);
}

void main() {
    vec3 p = in_pos;
    vec3 n = in_nrm;
    if (u_morph > 0) {
        p += u_morph_w.x * in_dpa + u_morph_w.y * in_dpb;
        if (u_morph > 1) {
            n += u_morph_w.x * in_dna + u_morph_w.y * in_dnb;
            float len = length(n);
            n = len > 0.0 ? n / len : n;
        }
    }
    vec3 wp;
    vec3 wn;
    if (u_skinned == 1 && u_method == 1) {
        vec4 r = vec4(0.0), d = vec4(0.0);
        float s = 0.0;
        vec4 pivot = texelFetch(u_palette, ivec2(0, int(in_j0.x)), 0);
        blend_dq(r, d, s, pivot, in_j0.x, in_w0.x); blend_dq(r, d, s, pivot, in_j0.y, in_w0.y);
        blend_dq(r, d, s, pivot, in_j0.z, in_w0.z); blend_dq(r, d, s, pivot, in_j0.w, in_w0.w);
        if (u_influences > 4) {
            blend_dq(r, d, s, pivot, in_j1.x, in_w1.x); blend_dq(r, d, s, pivot, in_j1.y, in_w1.y);
            blend_dq(r, d, s, pivot, in_j1.z, in_w1.z); blend_dq(r, d, s, pivot, in_j1.w, in_w1.w);
        }
        float len = length(r);
        r /= len;
        d /= len;
        vec3 t = 2.0 * (r.w * d.xyz - d.w * r.xyz + cross(r.xyz, d.xyz));   // 2 (d * conj(r)).xyz
        wp = qrot(r, p * s) + t;
        wn = qrot(r, n);
    } else if (u_skinned == 1) {
        mat3x4 m = mat3x4(0.0);   // rows of the blended (3, 4) matrix
        mat3x4 nm = mat3x4(0.0);
        blend(m, nm, in_j0.x, in_w0.x); blend(m, nm, in_j0.y, in_w0.y);
        blend(m, nm, in_j0.z, in_w0.z); blend(m, nm, in_j0.w, in_w0.w);
        if (u_influences > 4) {
            blend(m, nm, in_j1.x, in_w1.x); blend(m, nm, in_j1.y, in_w1.y);
            blend(m, nm, in_j1.z, in_w1.z); blend(m, nm, in_j1.w, in_w1.w);
        }
        vec4 p4 = vec4(p, 1.0);
        wp = vec3(dot(m[0], p4), dot(m[1], p4), dot(m[2], p4));
        wn = vec3(dot(nm[0].xyz, n), dot(nm[1].xyz, n), dot(nm[2].xyz, n));
    } else {
        wp = (u_model * vec4(p, 1.0)).xyz;
        wn = u_normal_mat * n;
    }
    v_pos = wp;
    v_nrm = wn;
    v_uv = in_uv;
    v_col = in_col;
    gl_Position = u_view_proj * vec4(wp, 1.0);
}
"""

MESH_FS = """
#version 330
in vec3 v_pos;
in vec3 v_nrm;
in vec2 v_uv;
in vec4 v_col;

uniform vec4 u_base_color;
uniform int u_has_normals;
uniform int u_has_texture;
uniform int u_has_colors;
uniform sampler2D u_texture;
uniform vec3 u_light_dir;
uniform vec3 u_eye;
uniform int u_shadow;           // 1: the contact-shadow pass (see animkit.render.shadow)
uniform vec3 u_shadow_heights;  // floor y, contact height, ambient height

out vec4 f_color;

void main() {
    vec3 n = u_has_normals == 1 ? v_nrm : cross(dFdx(v_pos), dFdy(v_pos));
    float len = length(n);
    n = len > 0.0 ? n / len : vec3(0.0, 1.0, 0.0);
    vec3 v = normalize(u_eye - v_pos);
    if (dot(n, v) < 0.0) n = -n;   // light both sides: robust to winding and open meshes
    vec4 base = u_base_color;
    if (u_has_colors == 1) base *= v_col;
    if (u_has_texture == 1) base *= texture(u_texture, v_uv);
    if (base.a < 0.1) discard;
    if (u_shadow == 1) {   // how near the floor: 1 on it, fading out above
        float dy = max(v_pos.y - u_shadow_heights.x, 0.0);
        float near_floor = 0.7 * (1.0 - smoothstep(0.0, u_shadow_heights.y, dy))
                         + 0.3 * (1.0 - smoothstep(0.0, u_shadow_heights.z, dy));
        f_color = vec4(near_floor, 0.0, 0.0, 1.0);
        return;
    }
    vec3 l = normalize(u_light_dir);
    float key = max(dot(n, l), 0.0);
    float fill = 0.25 * max(dot(n, normalize(vec3(-0.6, 0.2, -0.5))), 0.0);
    float hemi = 0.18 + 0.12 * n.y;
    float spec = 0.12 * pow(max(dot(n, normalize(l + v)), 0.0), 24.0);
    f_color = vec4(base.rgb * (hemi + 0.72 * key + fill) + vec3(spec), 1.0);
}
"""

GROUND_VS = """
#version 330
in vec3 in_pos;
uniform mat4 u_view_proj;
out vec3 v_pos;
void main() { v_pos = in_pos; gl_Position = u_view_proj * vec4(in_pos, 1.0); }
"""

GROUND_FS = """
#version 330
in vec3 v_pos;
uniform vec3 u_centre;
uniform float u_cell;
uniform float u_radius;
uniform vec3 u_background;
uniform int u_floor;              // 1: the checker floor, 0: the shadow alone
uniform int u_transparent;        // 1: premultiplied colour and coverage; 0: over u_background
uniform sampler2D u_shadow;       // the blurred contact-shadow mask
uniform vec3 u_shadow_box;        // x0, z0, size of the mask's square on the floor
uniform float u_shadow_strength;  // 0: no shadow
out vec4 f_color;
void main() {
    vec2 c = floor((v_pos.xz - u_centre.xz) / u_cell);
    float checker = mod(c.x + c.y, 2.0);
    vec3 col = mix(vec3(0.55, 0.57, 0.60), vec3(0.68, 0.70, 0.73), checker);
    float fade = clamp(length(v_pos.xz - u_centre.xz) / u_radius, 0.0, 1.0);
    float floor_a = u_floor == 1 ? 1.0 - fade * fade : 0.0;
    vec2 uv = (v_pos.xz - u_shadow_box.xy) / u_shadow_box.z;
    bool inside = all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0)));
    float s = u_shadow_strength > 0.0 && inside ? u_shadow_strength * texture(u_shadow, uv).r : 0.0;
    vec3 rgb = col * floor_a * (1.0 - s);   // premultiplied: the floor darkened by the shadow
    float a = s + floor_a * (1.0 - s);
    f_color = u_transparent == 1 ? vec4(rgb, a) : vec4(rgb + u_background * (1.0 - a), 1.0);
}
"""

LINES_VS = """
#version 330
in vec3 in_pos;
in vec3 in_col;
uniform mat4 u_view_proj;
uniform float u_point_size;
out vec3 v_col;
void main() { v_col = in_col; gl_Position = u_view_proj * vec4(in_pos, 1.0); gl_PointSize = u_point_size; }
"""

LINES_FS = """
#version 330
in vec3 v_col;
out vec4 f_color;
void main() { f_color = vec4(v_col, 1.0); }
"""

OVERLAY_VS = """
#version 330
in vec2 in_pos;
in vec2 in_uv;
out vec2 v_uv;
void main() { v_uv = in_uv; gl_Position = vec4(in_pos, 0.0, 1.0); }
"""

OVERLAY_FS = """
#version 330
in vec2 v_uv;
uniform sampler2D u_image;
out vec4 f_color;
void main() { f_color = texture(u_image, v_uv); }
"""
