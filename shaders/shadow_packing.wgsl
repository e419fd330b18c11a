// Depth in an RGBA8 colour (book §8.3.1, eq. 8.1–8.2) for maps that cannot be depth textures:
// four digits after the point, one per channel. The book's digits are base 256, but an 8-bit
// channel stores round(x · 255), which leaves about 8 bits (spec §4.4): these are base 255, so
// digit / 255 is stored exactly. Depth 1 is (1, 1, 1, 1), what a cleared map holds; no other
// depth has a digit of 255.

fn pack_depth(depth: f32) -> vec4<f32> {
    if depth >= 1.0 {
        return vec4<f32>(1.0);
    }
    var rest = max(depth, 0.0);
    var digits = vec4<f32>(0.0);
    for (var k = 0; k < 4; k++) {
        let scaled = rest * 255.0;
        let digit = min(floor(scaled), 254.0);
        digits[k] = digit / 255.0;
        rest = scaled - digit;
    }
    return digits;
}

fn unpack_depth(stored: vec4<f32>) -> f32 {
    if all(stored >= vec4<f32>(1.0)) {
        return 1.0;
    }
    let digits = round(stored * 255.0);
    return dot(digits, vec4<f32>(1.0 / 255.0, 1.0 / 65025.0, 1.0 / 16581375.0, 1.0 / 4228250625.0));
}
