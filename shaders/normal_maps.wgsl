// How a unit normal is stored in 8 bits a channel (book §7.8.2 decodes 2 · texel − 1): centred on
// 128, so that the flat normal (0, 0, 1) is exactly (128, 128, 255), which 2 · texel − 1 reads as
// tilted by 1/255 in x and y.

fn decode_normal(texel: vec3<f32>) -> vec3<f32> {
    return clamp((texel * 255.0 - vec3<f32>(128.0)) / 127.0, vec3<f32>(-1.0), vec3<f32>(1.0));
}

fn encode_normal(n: vec3<f32>) -> vec3<f32> {
    return (n * 127.0 + vec3<f32>(128.0)) / 255.0;
}
